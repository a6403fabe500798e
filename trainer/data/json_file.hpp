#pragma once
// Reading the dataset layouts' JSON files (our index.json and views.json, Pix3D's pix3d.json)
// and checking the names and paths in them. Every failure is an nvs::Error whose one-line
// message starts with `where` (the file, and the record within it).
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace nvs::data {

// The parsed file; a missing file or malformed JSON is an error naming the file (and, for a
// parse error, the line and column).
nlohmann::json read_json_file(const std::filesystem::path& path);

// obj[key] when obj is an object holding key with the type asked for; otherwise an error
// "WHERE: 'key' missing or not a string" (or "a number", "an integer", "an array").
const std::string& json_string(const nlohmann::json& obj, const char* key, const std::string& where);
double json_number(const nlohmann::json& obj, const char* key, const std::string& where);
int json_int(const nlohmann::json& obj, const char* key, const std::string& where);
const nlohmann::json& json_array(const nlohmann::json& obj, const char* key, const std::string& where);

// A single path component that names a directory entry: not empty, not "." or "..", no '/',
// '\\' or control character (NUL, a newline, an escape). Such a name joined to a directory
// stays inside it, and a message can name it on one line.
bool is_plain_name(std::string_view name);
// A relative path without ".." components, that joined to a directory stays inside it;
// otherwise an error "WHERE: 'key' path '...' is absolute" (or "... goes up with '..'").
std::filesystem::path relative_inside(const std::string& path, const char* key, const std::string& where);

}  // namespace nvs::data
