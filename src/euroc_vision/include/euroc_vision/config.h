// A node's parameter defaults from its config file (config/vision.yaml): ROS-free.
#pragma once

#include <map>
#include <string>

namespace euroc_vision {

// Parameter name -> the scalar's text; nested mappings are joined with '/' ("scene/leaf").
using ConfigDefaults = std::map<std::string, std::string>;

// Reads the YAML file at `path`: a mapping whose values are scalars or mappings of the same
// kind. False, with a message that names the file, when it cannot be read, is no YAML, is no
// such mapping (a sequence, an empty value, a key that is no scalar) or names a parameter
// twice.
bool loadConfigDefaults(const std::string& path, ConfigDefaults* out, std::string* error);

// A scalar's text as a parameter type; false when it is not one: a double is a finite
// number, an int an integer (no fraction), a bool true or false, a string any text.
bool parseConfigValue(const std::string& text, double* value);
bool parseConfigValue(const std::string& text, int* value);
bool parseConfigValue(const std::string& text, bool* value);
bool parseConfigValue(const std::string& text, std::string* value);

}  // namespace euroc_vision
