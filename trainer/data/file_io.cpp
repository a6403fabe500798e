#include "file_io.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <system_error>

#include "engine/error.hpp"

namespace nvs::data {

namespace fs = std::filesystem;

std::string read_file_bytes(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw Error(path.string() + ": no such file");
  if (!fs::is_regular_file(path, ec)) throw Error(path.string() + ": not a regular file");
  FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw Error(path.string() + ": cannot open (" + std::strerror(errno) + ")");
  std::string bytes;
  char buffer[1 << 16];
  size_t n;
  while ((n = std::fread(buffer, 1, sizeof buffer, f)) > 0) bytes.append(buffer, n);
  bool failed = std::ferror(f) != 0;
  std::fclose(f);
  if (failed) throw Error(path.string() + ": read error");
  return bytes;
}

void write_file_atomically(const fs::path& path, std::string_view bytes) {
  static std::atomic<uint64_t> counter{0};
  std::string name = ".";  // appended piece by piece: GCC 12 warns wrongly (-Wrestrict) about "." + string
  name += path.filename().string();
  name += ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter.fetch_add(1));
  const fs::path tmp = path.parent_path() / name;
  int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw Error(path.string() + ": cannot write (" + std::strerror(errno) + ")");
  auto fail = [&](const char* what) {
    const int e = errno;
    ::close(fd);
    ::unlink(tmp.c_str());
    throw Error(path.string() + ": " + what + " (" + std::strerror(e) + ")");
  };
  for (size_t done = 0; done < bytes.size();) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail("write failed");
    done += size_t(n);
  }
  // On disk before the rename makes it visible: a crash leaves the old file or the new one.
  if (::fsync(fd) != 0) fail("write failed");
  if (::close(fd) != 0) {
    ::unlink(tmp.c_str());
    throw Error(path.string() + ": write failed (" + std::strerror(errno) + ")");
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    ::unlink(tmp.c_str());
    throw Error(path.string() + ": cannot rename the written file into place (" + std::strerror(e) + ")");
  }
}

void remove_stale_temporaries(const fs::path& dir) {
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    const size_t at = name.rfind(".tmp-");
    if (name.empty() || name[0] != '.' || at == std::string::npos || !e.is_regular_file(ec)) continue;
    int64_t pid = 0;
    const char* digits = name.c_str() + at + 5;
    const auto [end, err] = std::from_chars(digits, name.c_str() + name.size(), pid);
    if (err != std::errc() || end == digits || *end != '-' || pid <= 0 || pid == ::getpid()) continue;
    if (::kill(pid_t(pid), 0) != 0 && errno == ESRCH) fs::remove(e.path(), ec);
  }
}

DirectoryLock::DirectoryLock(const fs::path& dir, const std::string& user) {
  const fs::path path = dir / ".lock";
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw Error(path.string() + ": cannot create (" + std::strerror(errno) + ")");
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int e = errno;
    ::close(fd_);
    throw Error(dir.string() + (e == EWOULDBLOCK ? ": in use by another " + user + " (one process at a time writes it)"
                                                 : ": cannot lock (" + std::string(std::strerror(e)) + ")"));
  }
}

DirectoryLock::~DirectoryLock() { ::close(fd_); }

bool TextLines::next(std::string_view& line) {
  if (pos_ >= text_.size()) return false;
  // "\n", "\r\n" and a lone "\r" all end a line, as in tinyobjloader's reader: a line this
  // class checks is a line that library parses.
  size_t end = text_.find_first_of("\r\n", pos_);
  if (end == std::string_view::npos) end = text_.size();
  line = text_.substr(pos_, end - pos_);
  pos_ = end + 1;
  if (end < text_.size() && text_[end] == '\r' && pos_ < text_.size() && text_[pos_] == '\n') ++pos_;
  ++number_;
  return true;
}

std::vector<std::string_view> split_words(std::string_view line) {
  std::vector<std::string_view> words;
  size_t i = 0;
  while (true) {
    i = line.find_first_not_of(" \t", i);
    if (i == std::string_view::npos) break;
    size_t end = line.find_first_of(" \t", i);
    if (end == std::string_view::npos) end = line.size();
    words.push_back(line.substr(i, end - i));
    i = end;
  }
  return words;
}

std::string_view strip_comment(std::string_view line, char marker) {
  size_t hash = line.find(marker);
  return hash == std::string_view::npos ? line : line.substr(0, hash);
}

bool parse_float(std::string_view token, float& value) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  if (token.empty()) return false;
  const char* last = token.data() + token.size();
  auto [end, ec] = std::from_chars(token.data(), last, value);
  if (ec == std::errc::result_out_of_range) {
    // A float overflows or underflows: 1e-50 is 0 and 1e50 is inf (which validate() refuses).
    double wide = 0;
    auto [wide_end, wide_ec] = std::from_chars(token.data(), last, wide);
    value = float(wide);
    return wide_ec == std::errc() && wide_end == last;
  }
  return ec == std::errc() && end == last;
}

bool parse_int(std::string_view token, int64_t& value) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  if (token.empty()) return false;
  auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  return ec == std::errc() && end == token.data() + token.size();
}

void append_float(std::string& out, float value) {
  char buffer[32];
  auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, ec == std::errc() ? end : buffer);
}

void append_line(std::string& out, const char* key, std::initializer_list<float> values) {
  out += key;
  for (float v : values) {
    out += ' ';
    append_float(out, v);
  }
  out += '\n';
}

std::string lower_extension(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext;
}

}  // namespace nvs::data
