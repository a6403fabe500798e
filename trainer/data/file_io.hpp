#pragma once
// What the mesh and voxel file readers and writers share: whole-file reads, writes that a
// reader never sees half done, text split into numbered lines and words, and strict
// locale-independent numbers (std::from_chars / std::to_chars), so "1.5x" or "abc" is an error
// rather than the silent 0 of atof.
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <string>
#include <string_view>
#include <vector>

namespace nvs::data {

// The whole file; throws nvs::Error naming the file if it is missing, not a regular file or
// unreadable.
std::string read_file_bytes(const std::filesystem::path& path);
// Writes to a temporary name in the same directory, fsyncs and renames it over `path`: readers
// (and a run after a crash) see the old file or the new one, never a part.
void write_file_atomically(const std::filesystem::path& path, std::string_view bytes);
// Removes from `dir` (not below it) the temporary files that a write of the kind above (or
// safetensors::write) left when its process was killed: ".NAME.tmp-PID-..." whose PID is no
// live process. A directory that a run (re)opens thus holds only whole files.
void remove_stale_temporaries(const std::filesystem::path& dir);

// An exclusive claim on a directory (flock on DIR/.lock) for as long as the object lives; the
// system drops it when the process ends, however it ends. Throws nvs::Error naming the
// directory and `user` when another process holds it: two runs writing one run directory or
// one store would overwrite each other's files.
class DirectoryLock {
 public:
  DirectoryLock(const std::filesystem::path& dir, const std::string& user);
  ~DirectoryLock();
  DirectoryLock(const DirectoryLock&) = delete;
  DirectoryLock& operator=(const DirectoryLock&) = delete;

 private:
  int fd_ = -1;
};

// Lines of a text, numbered from 1, without their "\n" or "\r\n".
class TextLines {
 public:
  explicit TextLines(std::string_view text) : text_(text) {}
  bool next(std::string_view& line);  // false at the end of the text
  size_t number() const { return number_; }  // of the line `next` returned last

 private:
  std::string_view text_;
  size_t pos_ = 0, number_ = 0;
};

std::vector<std::string_view> split_words(std::string_view line);  // at spaces and tabs
std::string_view strip_comment(std::string_view line, char marker = '#');

// The whole token as a number (a leading '+' allowed); false if any of it is not.
bool parse_float(std::string_view token, float& value);
bool parse_int(std::string_view token, int64_t& value);
// The shortest text that reads back as exactly `value`.
void append_float(std::string& out, float value);
// "KEY v1 v2 ...\n", each value as append_float writes it (OBJ, MTL and binvox lines).
void append_line(std::string& out, const char* key, std::initializer_list<float> values);

// The file's extension in lower case, with its dot ("model.OBJ" -> ".obj").
std::string lower_extension(const std::filesystem::path& path);

}  // namespace nvs::data
