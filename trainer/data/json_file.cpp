#include "json_file.hpp"

#include <algorithm>
#include <fstream>
#include <iterator>

#include "engine/error.hpp"
#include "file_io.hpp"

namespace nvs::data {

namespace fs = std::filesystem;
using json = nlohmann::json;

json read_json_file(const fs::path& path) {
  const std::string text = read_file_bytes(path);
  try {
    return json::parse(text);
  } catch (const json::exception& e) {
    // "[json.exception.parse_error.101] parse error at line 3, column 7: ..." (or out_of_range:
    // a number too large for a double) without the library's tag; the lexer already escapes
    // control characters, so this stays one line.
    std::string what = e.what();
    size_t tag_end = what.find("] ");
    throw Error(path.string() + ": not valid JSON: " + (tag_end == std::string::npos ? what : what.substr(tag_end + 2)));
  }
}

static const json* member(const json& obj, const char* key) {
  if (!obj.is_object()) return nullptr;
  auto it = obj.find(key);
  return it == obj.end() ? nullptr : &*it;
}

static Error missing(const std::string& where, const char* key, const char* what) {
  return Error(where + ": '" + key + "' missing or not " + what);
}

const std::string& json_string(const json& obj, const char* key, const std::string& where) {
  const json* v = member(obj, key);
  if (!v || !v->is_string()) throw missing(where, key, "a string");
  return v->get_ref<const std::string&>();
}

double json_number(const json& obj, const char* key, const std::string& where) {
  const json* v = member(obj, key);
  if (!v || !v->is_number()) throw missing(where, key, "a number");
  return v->get<double>();
}

int json_int(const json& obj, const char* key, const std::string& where) {
  const json* v = member(obj, key);
  if (!v || !v->is_number_integer() || *v < json(-(1ll << 31)) || *v > json((1ll << 31) - 1)) throw missing(where, key, "an integer");
  return v->get<int>();
}

const json& json_array(const json& obj, const char* key, const std::string& where) {
  const json* v = member(obj, key);
  if (!v || !v->is_array()) throw missing(where, key, "an array");
  return *v;
}

bool is_plain_name(std::string_view name) {
  if (name.empty() || name == "." || name == "..") return false;
  return std::none_of(name.begin(), name.end(), [](char c) { return c == '/' || c == '\\' || static_cast<unsigned char>(c) < 0x20 || c == 0x7f; });
}

fs::path relative_inside(const std::string& path, const char* key, const std::string& where) {
  fs::path p(path);
  if (path.empty()) throw Error(where + ": '" + key + "' is an empty path");
  if (p.is_absolute() || p.has_root_path()) throw Error(where + ": '" + key + "' path " + quote(path) + " is absolute");
  for (const auto& part : p)
    if (part == "..") throw Error(where + ": '" + key + "' path " + quote(path) + " goes up with '..'");
  return p;
}

}  // namespace nvs::data
