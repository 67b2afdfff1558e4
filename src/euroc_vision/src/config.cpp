// The config file's defaults with libyaml's document API, as description.cpp parses the
// description (Debian has no yaml-cpp).
#include "euroc_vision/config.h"

#include <yaml.h>

#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iterator>

namespace euroc_vision {
namespace {

// The mapping `n` into `out` under `prefix`; false + why on anything but scalars and mappings.
bool flatten(yaml_document_t* doc, yaml_node_t* n, const std::string& prefix, int depth,
             ConfigDefaults* out, std::string* why) {
  if (n == nullptr || n->type != YAML_MAPPING_NODE)
    return (*why = "the file is not a mapping", false);  // (the nested ones are, by the caller)
  if (depth > 16) return (*why = prefix + ": nested too deep", false);
  for (yaml_node_pair_t* p = n->data.mapping.pairs.start; p < n->data.mapping.pairs.top; ++p) {
    yaml_node_t* key = yaml_document_get_node(doc, p->key);
    yaml_node_t* value = yaml_document_get_node(doc, p->value);
    if (key == nullptr || key->type != YAML_SCALAR_NODE || key->data.scalar.length == 0)
      return (*why = "a key " +
                     (prefix.empty() ? std::string("at the top")
                                     : "under " + prefix.substr(0, prefix.size() - 1)) +
                     " is not a name",
              false);
    const std::string name =
        prefix +
        std::string(reinterpret_cast<const char*>(key->data.scalar.value), key->data.scalar.length);
    if (value != nullptr && value->type == YAML_MAPPING_NODE) {
      if (!flatten(doc, value, name + "/", depth + 1, out, why)) return false;
      continue;
    }
    if (value == nullptr || value->type != YAML_SCALAR_NODE)
      return (*why = name + ": not a scalar value", false);
    const std::string text(reinterpret_cast<const char*>(value->data.scalar.value),
                           value->data.scalar.length);
    if (value->data.scalar.style == YAML_PLAIN_SCALAR_STYLE &&
        (text.empty() || text == "~" || text == "null" || text == "Null" || text == "NULL"))
      return (*why = name + ": no value", false);
    if (!out->emplace(name, text).second) return (*why = name + ": given twice", false);
  }
  return true;
}

}  // namespace

bool loadConfigDefaults(const std::string& path, ConfigDefaults* out, std::string* error) {
  std::ifstream file(path);
  if (!file) return (*error = path + ": cannot read the node's parameter defaults", false);
  const std::string yaml_text((std::istreambuf_iterator<char>(file)),
                              std::istreambuf_iterator<char>());
  if (file.bad()) return (*error = path + ": cannot read the node's parameter defaults", false);
  yaml_parser_t parser;
  yaml_document_t doc;
  if (!yaml_parser_initialize(&parser)) return (*error = path + ": yaml parser init failed", false);
  yaml_parser_set_input_string(&parser, reinterpret_cast<const unsigned char*>(yaml_text.data()),
                               yaml_text.size());
  if (!yaml_parser_load(&parser, &doc)) {
    *error = path + ": " + (parser.problem ? parser.problem : "yaml parse error") + " at line " +
             std::to_string(parser.problem_mark.line + 1);
    yaml_parser_delete(&parser);
    return false;
  }
  ConfigDefaults values;
  std::string why;
  const bool ok = flatten(&doc, yaml_document_get_root_node(&doc), "", 0, &values, &why);
  yaml_document_delete(&doc);
  yaml_parser_delete(&parser);
  if (!ok) return (*error = path + ": " + why, false);
  if (values.empty()) return (*error = path + ": names no parameter", false);
  *out = values;
  return true;
}

bool parseConfigValue(const std::string& text, double* value) {
  if (text.empty()) return false;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end == nullptr || *end != '\0' || !std::isfinite(v)) return false;
  *value = v;
  return true;
}

bool parseConfigValue(const std::string& text, int* value) {
  if (text.empty()) return false;
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (end == nullptr || *end != '\0' || errno == ERANGE || v < INT_MIN || v > INT_MAX) return false;
  *value = static_cast<int>(v);
  return true;
}

bool parseConfigValue(const std::string& text, bool* value) {
  if (text == "true" || text == "True" || text == "TRUE") return (*value = true, true);
  if (text == "false" || text == "False" || text == "FALSE") return (*value = false, true);
  return false;
}

bool parseConfigValue(const std::string& text, std::string* value) {
  *value = text;
  return true;
}

}  // namespace euroc_vision
