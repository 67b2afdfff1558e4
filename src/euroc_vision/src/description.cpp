// Parsing of the public description with libyaml's document API (Debian has no yaml-cpp).
#include "euroc_vision/description.h"

#include <yaml.h>

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <memory>

namespace euroc_vision {
namespace {

// A plain tree of the YAML document: scalars, sequences, mappings (keys are scalars).
struct Node {
  enum Kind { NONE, SCALAR, SEQUENCE, MAPPING } kind = NONE;
  std::string scalar;
  std::vector<Node> items;
  std::vector<std::pair<std::string, Node>> entries;

  const Node* get(const std::string& key) const {
    if (kind != MAPPING) return nullptr;
    for (const auto& e : entries)
      if (e.first == key) return &e.second;
    return nullptr;
  }
};

Node convert(yaml_document_t* doc, yaml_node_t* n, int depth) {
  Node out;
  if (n == nullptr || depth > 64) return out;
  switch (n->type) {
    case YAML_SCALAR_NODE:
      out.kind = Node::SCALAR;
      out.scalar.assign(reinterpret_cast<const char*>(n->data.scalar.value), n->data.scalar.length);
      break;
    case YAML_SEQUENCE_NODE:
      out.kind = Node::SEQUENCE;
      for (yaml_node_item_t* it = n->data.sequence.items.start; it < n->data.sequence.items.top;
           ++it)
        out.items.push_back(convert(doc, yaml_document_get_node(doc, *it), depth + 1));
      break;
    case YAML_MAPPING_NODE:
      out.kind = Node::MAPPING;
      for (yaml_node_pair_t* p = n->data.mapping.pairs.start; p < n->data.mapping.pairs.top; ++p) {
        Node key = convert(doc, yaml_document_get_node(doc, p->key), depth + 1);
        Node value = convert(doc, yaml_document_get_node(doc, p->value), depth + 1);
        out.entries.emplace_back(key.scalar, std::move(value));
      }
      break;
    default:
      break;
  }
  return out;
}

bool toDouble(const Node* n, double* v) {
  if (n == nullptr || n->kind != Node::SCALAR || n->scalar.empty()) return false;
  char* end = nullptr;
  *v = std::strtod(n->scalar.c_str(), &end);
  return end != nullptr && *end == '\0' && std::isfinite(*v);
}

template <size_t N>
bool toArray(const Node* n, std::array<double, N>* out) {
  if (n == nullptr || n->kind != Node::SEQUENCE || n->items.size() != N) return false;
  for (size_t i = 0; i < N; ++i)
    if (!toDouble(&n->items[i], &(*out)[i])) return false;
  return true;
}

bool parseHex(std::string s, std::string* hex, std::array<uint8_t, 3>* rgb) {
  if (!s.empty() && s[0] == '#') s = s.substr(1);
  if (s.size() != 6) return false;
  for (char& c : s) {
    if (!std::isxdigit(static_cast<unsigned char>(c))) return false;
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  *hex = s;
  for (int i = 0; i < 3; ++i) (*rgb)[i] = std::stoi(s.substr(2 * i, 2), nullptr, 16);
  return true;
}

bool parseShape(const Node& n, Shape* shape, std::string* why) {
  const Node* type = n.get("type");
  if (type == nullptr || type->kind != Node::SCALAR) return (*why = "type missing", false);
  std::array<double, 6> pose{{0, 0, 0, 0, 0, 0}};
  if (n.get("pose") != nullptr && !toArray(n.get("pose"), &pose))
    return (*why = "pose must be 6 numbers", false);
  shape->pose = poseFromXyzRpy(pose);
  if (type->scalar == "box") {
    std::array<double, 3> size;
    if (!toArray(n.get("size"), &size)) return (*why = "box size must be 3 numbers", false);
    shape->type = Shape::BOX;
    shape->size = Eigen::Vector3d(size[0], size[1], size[2]);
    if (shape->size.minCoeff() <= 0.0) return (*why = "box size must be > 0", false);
  } else if (type->scalar == "cylinder") {
    shape->type = Shape::CYLINDER;
    if (!toDouble(n.get("radius"), &shape->radius) || !toDouble(n.get("length"), &shape->length) ||
        shape->radius <= 0.0 || shape->length <= 0.0)
      return (*why = "cylinder needs radius and length > 0", false);
  } else if (type->scalar == "sphere") {
    shape->type = Shape::SPHERE;
    if (!toDouble(n.get("radius"), &shape->radius) || shape->radius <= 0.0)
      return (*why = "sphere needs radius > 0", false);
  } else {
    return (*why = "unknown type '" + type->scalar + "'", false);
  }
  return true;
}

}  // namespace

Eigen::Isometry3d poseFromXyzRpy(const std::array<double, 6>& v) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(v[5], Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(v[4], Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(v[3], Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
  return T;
}

bool parseDescription(const std::string& yaml_text, SceneDescription* out, std::string* error) {
  yaml_parser_t parser;
  yaml_document_t doc;
  if (!yaml_parser_initialize(&parser)) return (*error = "yaml: parser init failed", false);
  yaml_parser_set_input_string(&parser, reinterpret_cast<const unsigned char*>(yaml_text.data()),
                               yaml_text.size());
  if (!yaml_parser_load(&parser, &doc)) {
    *error = std::string("yaml: ") + (parser.problem ? parser.problem : "parse error") +
             " at line " + std::to_string(parser.problem_mark.line + 1);
    yaml_parser_delete(&parser);
    return false;
  }
  Node root = convert(&doc, yaml_document_get_root_node(&doc), 0);
  yaml_document_delete(&doc);
  yaml_parser_delete(&parser);
  if (root.kind != Node::MAPPING) return (*error = "description: not a mapping", false);

  SceneDescription desc;
  if (const Node* table = root.get("table")) {
    std::array<double, 2> size;
    if (table->get("size") != nullptr) {
      if (!toArray(table->get("size"), &size) || size[0] <= 0.0 || size[1] <= 0.0)
        return (*error = "table.size: must be two numbers > 0", false);
      desc.table_size_x = size[0];
      desc.table_size_y = size[1];
    }
  }
  const Node* objects = root.get("objects");
  if (objects != nullptr && objects->kind == Node::MAPPING) {
    for (const auto& entry : objects->entries) {
      const std::string key = "objects." + entry.first;
      ObjectSpec obj;
      obj.name = entry.first;
      const Node* color = entry.second.get("color");
      if (color == nullptr || !parseHex(color->scalar, &obj.color_hex, &obj.rgb))
        return (*error = key + ".color: must be six hex digits", false);
      const Node* shapes = entry.second.get("shape");
      if (shapes == nullptr || shapes->kind != Node::SEQUENCE || shapes->items.empty())
        return (*error = key + ".shape: must be a non-empty list", false);
      for (size_t i = 0; i < shapes->items.size(); ++i) {
        Shape s;
        std::string why;
        if (!parseShape(shapes->items[i], &s, &why))
          return (*error = key + ".shape[" + std::to_string(i) + "]: " + why, false);
        obj.shapes.push_back(s);
      }
      desc.objects[obj.name] = obj;
    }
  } else if (objects != nullptr && !(objects->kind == Node::SCALAR && objects->scalar.empty())) {
    return (*error = "objects: must be a mapping", false);
  }
  *out = desc;
  return true;
}

}  // namespace euroc_vision
