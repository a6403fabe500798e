#include "safetensors.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <system_error>

#include "error.hpp"

static_assert(std::endian::native == std::endian::little, "safetensors data is little-endian; so must the host be");

namespace nvs::safetensors {
namespace {

using json = nlohmann::json;

constexpr size_t max_rank = 16;

enum class DType { F32, F64, I64, I32 };

std::optional<DType> parse_dtype(const std::string& s) {
  if (s == "F32") return DType::F32;
  if (s == "F64") return DType::F64;
  if (s == "I64") return DType::I64;
  if (s == "I32") return DType::I32;
  return std::nullopt;
}
const char* dtype_name(DType d) {
  switch (d) {
    case DType::F32: return "F32";
    case DType::F64: return "F64";
    case DType::I64: return "I64";
    case DType::I32: return "I32";
  }
  return "?";
}
uint64_t dtype_size(DType d) { return d == DType::F64 || d == DType::I64 ? 8 : 4; }

std::string shape_str(const std::vector<int64_t>& shape) {
  if (shape.empty()) return "[] (scalar)";
  std::string s;
  for (size_t i = 0; i < shape.size(); ++i) {
    if (i) s += 'x';
    s += std::to_string(shape[i]);
  }
  return s;
}

std::string offsets_str(uint64_t b, uint64_t e) {
  std::string s = "[";
  s += std::to_string(b);
  s += ", ";
  s += std::to_string(e);
  s += ']';
  return s;
}

struct Entry {
  std::optional<DType> dtype;
  std::optional<std::vector<int64_t>> shape;
  std::optional<std::pair<uint64_t, uint64_t>> offsets;
};

// Checks the header's structure as it is parsed, so that a hostile header is refused at its
// first wrong value and costs no more memory than the tensors it validly names.
class HeaderParser : public nlohmann::json_sax<json> {
 public:
  std::map<std::string, Entry> entries;
  std::map<std::string, std::string> metadata;
  std::string error;

  bool null() override { return scalar("null"); }
  bool boolean(bool) override { return scalar("a boolean"); }
  bool number_float(number_float_t, const string_t&) override { return scalar("a non-integer number"); }
  bool binary(binary_t&) override { return scalar("binary data"); }
  bool number_integer(number_integer_t v) override { return integer(v < 0, v < 0 ? 0 : uint64_t(v), v); }
  bool number_unsigned(number_unsigned_t v) override { return integer(false, v, 0); }

  bool string(string_t& v) override {
    if (state_ == State::MetaValue) {
      metadata[key_] = v;
      state_ = State::Meta;
      return true;
    }
    if (state_ == State::TensorValue && field_ == "dtype") {
      auto d = parse_dtype(v);
      if (!d) {
        static const char* known[] = {"F16", "BF16", "F8_E4M3", "F8_E5M2", "I8", "U8", "I16", "U16", "U32", "U64", "BOOL"};
        bool is_known = std::find(std::begin(known), std::end(known), v) != std::end(known);
        return fail(tensor() + (is_known ? "dtype " + quote(v) + " is not supported (only F32, F64, I64 and I32 are)"
                                         : "unknown dtype " + quote(v)));
      }
      entry_->dtype = d;
      state_ = State::Tensor;
      return true;
    }
    return scalar("a string");
  }

  bool start_object(std::size_t) override {
    switch (state_) {
      case State::Start: state_ = State::Top; return true;
      case State::TopValue:
        if (key_ == "__metadata__") {
          state_ = State::Meta;
        } else {
          name_ = key_;
          auto [it, fresh] = entries.try_emplace(name_);
          if (!fresh) return fail("tensor " + quote(name_) + " is named twice");
          entry_ = &it->second;
          state_ = State::Tensor;
        }
        return true;
      default: return scalar("an object");
    }
  }

  bool key(string_t& k) override {
    if (state_ == State::Top) {
      if (k == "__metadata__" && seen_metadata_) return fail("\"__metadata__\" appears twice");
      if (k == "__metadata__") seen_metadata_ = true;
      key_ = k;
      state_ = State::TopValue;
      return true;
    }
    if (state_ == State::Meta) {
      if (metadata.count(k)) return fail("__metadata__ key " + quote(k) + " appears twice");
      key_ = k;
      state_ = State::MetaValue;
      return true;
    }
    // state_ == Tensor: the only other state in which the parser reads keys
    field_ = k;
    if (k != "dtype" && k != "shape" && k != "data_offsets") return fail(tensor() + "unknown field " + quote(k));
    if ((k == "dtype" && entry_->dtype) || (k == "shape" && entry_->shape) || (k == "data_offsets" && entry_->offsets))
      return fail(tensor() + "field " + quote(k) + " appears twice");
    state_ = State::TensorValue;
    return true;
  }

  bool end_object() override {
    switch (state_) {
      case State::Top: state_ = State::Done; return true;
      case State::Meta: state_ = State::Top; return true;
      case State::Tensor:
        if (!entry_->dtype) return fail(tensor() + "no \"dtype\"");
        if (!entry_->shape) return fail(tensor() + "no \"shape\"");
        if (!entry_->offsets) return fail(tensor() + "no \"data_offsets\"");
        state_ = State::Top;
        return true;
      default: return fail("malformed header");
    }
  }

  bool start_array(std::size_t) override {
    if (state_ == State::TensorValue && field_ == "shape") {
      entry_->shape.emplace();
      state_ = State::Shape;
      return true;
    }
    if (state_ == State::TensorValue && field_ == "data_offsets") {
      offsets_.clear();
      state_ = State::Offsets;
      return true;
    }
    return scalar("an array");
  }

  bool end_array() override {
    if (state_ == State::Shape) {
      state_ = State::Tensor;
      return true;
    }
    if (state_ == State::Offsets) {
      if (offsets_.size() != 2) return fail(tensor() + "data_offsets must hold two numbers, not " + std::to_string(offsets_.size()));
      entry_->offsets = std::pair{offsets_[0], offsets_[1]};
      state_ = State::Tensor;
      return true;
    }
    return fail("malformed header");
  }

  bool parse_error(std::size_t position, const std::string&, const nlohmann::detail::exception&) override {
    error = "header is not valid JSON (at byte " + std::to_string(position) + " of the header)";
    return false;
  }

 private:
  enum class State { Start, Top, TopValue, Meta, MetaValue, Tensor, TensorValue, Shape, Offsets, Done };
  State state_ = State::Start;
  std::string key_, name_, field_;
  Entry* entry_ = nullptr;
  std::vector<uint64_t> offsets_;
  bool seen_metadata_ = false;

  std::string tensor() const { return "tensor " + quote(name_) + ": "; }
  bool fail(std::string msg) {
    error = std::move(msg);
    return false;
  }

  bool integer(bool negative, uint64_t u, int64_t s) {
    if (state_ == State::Shape) {
      if (negative) return fail(tensor() + "negative dimension " + std::to_string(s) + " in shape");
      if (u > uint64_t(INT64_MAX)) return fail(tensor() + "dimension " + std::to_string(u) + " is too large");
      if (entry_->shape->size() == max_rank) return fail(tensor() + "shape has more than " + std::to_string(max_rank) + " dimensions");
      entry_->shape->push_back(int64_t(u));
      return true;
    }
    if (state_ == State::Offsets) {
      if (negative) return fail(tensor() + "negative data offset " + std::to_string(s));
      if (offsets_.size() == 2) return fail(tensor() + "data_offsets must hold two numbers, not more");
      offsets_.push_back(u);
      return true;
    }
    return scalar("a number");
  }

  // A value where the header allows none of its kind.
  bool scalar(const std::string& what) {
    switch (state_) {
      case State::Start: return fail("header is not a JSON object");
      case State::TopValue:
        return fail(key_ == "__metadata__" ? "\"__metadata__\" is " + what + ", not an object"
                                           : "tensor " + quote(key_) + " is " + what + ", not an object");
      case State::MetaValue: return fail("__metadata__ value for " + quote(key_) + " is " + what + ", not a string");
      case State::TensorValue:
        if (field_ == "dtype") return fail(tensor() + "dtype is " + what + ", not a string");
        return fail(tensor() + field_ + " is " + what + ", not an array");
      case State::Shape: return fail(tensor() + "shape holds " + what + ", not an integer");
      case State::Offsets: return fail(tensor() + "data_offsets holds " + what + ", not an integer");
      default: return fail("malformed header");
    }
  }
};

struct Fd {
  int fd = -1;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

[[noreturn]] void fail(const std::filesystem::path& path, const std::string& problem) {
  throw Error(path.string() + ": " + problem);
}

// Reads exactly n bytes at `offset`, or says why not.
void read_at(const std::filesystem::path& path, int fd, void* dst, uint64_t n, uint64_t offset) {
  auto* p = static_cast<char*>(dst);
  while (n > 0) {
    ssize_t got = ::pread(fd, p, size_t(std::min<uint64_t>(n, 1 << 30)), off_t(offset));
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) fail(path, std::string("read failed: ") + std::strerror(errno));
    if (got == 0) fail(path, "file is truncated (it shrank while being read)");
    p += got;
    n -= uint64_t(got);
    offset += uint64_t(got);
  }
}

void write_all(int fd, const void* src, size_t n) {
  auto* p = static_cast<const char*>(src);
  while (n > 0) {
    ssize_t put = ::write(fd, p, n);
    if (put < 0 && errno == EINTR) continue;
    if (put < 0) throw std::system_error(errno, std::generic_category());
    p += put;
    n -= size_t(put);
  }
}

template <typename T>
void convert(const std::vector<char>& raw, std::vector<float>& out) {
  for (size_t i = 0; i < out.size(); ++i) {
    T v;
    std::memcpy(&v, raw.data() + i * sizeof(T), sizeof(T));
    out[i] = static_cast<float>(v);
  }
}

}  // namespace

File read(const std::filesystem::path& path, Int64s int64s) {
  Fd f;
  f.fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (f.fd < 0) fail(path, std::string("cannot open: ") + std::strerror(errno));
  struct stat st {};
  if (::fstat(f.fd, &st) != 0) fail(path, std::string("cannot stat: ") + std::strerror(errno));
  if (!S_ISREG(st.st_mode)) fail(path, "not a regular file");
  const uint64_t size = uint64_t(st.st_size);
  if (size < 8) fail(path, "file is " + std::to_string(size) + " bytes, too short for the 8-byte header length");

  unsigned char len_bytes[8];
  read_at(path, f.fd, len_bytes, 8, 0);
  uint64_t header_len = 0;
  for (int i = 7; i >= 0; --i) header_len = (header_len << 8) | len_bytes[i];
  if (header_len > max_header_bytes)
    fail(path, "header length " + std::to_string(header_len) + " is over the limit of " + std::to_string(max_header_bytes) + " bytes");
  if (header_len > size - 8)
    fail(path, "header length " + std::to_string(header_len) + " exceeds file size " + std::to_string(size));

  std::string header(size_t(header_len), '\0');
  read_at(path, f.fd, header.data(), header_len, 8);
  HeaderParser parser;
  bool ok = json::sax_parse(header, &parser, json::input_format_t::json, /*strict=*/true);
  if (!ok) fail(path, parser.error.empty() ? "header is not valid JSON" : parser.error);

  const uint64_t data_start = 8 + header_len, data_size = size - data_start;
  struct Range {
    uint64_t begin, end;
    const std::string* name;
  };
  std::vector<Range> ranges;
  for (const auto& [name, e] : parser.entries) {
    const auto [begin, end] = *e.offsets;
    const std::string where = "tensor " + quote(name) + ": data_offsets " + offsets_str(begin, end);
    if (begin > end) fail(path, where + " end before they begin");
    // The shape's byte count, unless it overflows 64 bits.
    uint64_t bytes = dtype_size(*e.dtype);
    bool overflow = false;
    for (int64_t d : *e.shape) overflow = overflow || __builtin_mul_overflow(bytes, uint64_t(d), &bytes);
    if (std::find(e.shape->begin(), e.shape->end(), 0) != e.shape->end()) bytes = 0, overflow = false;
    if (overflow || bytes != end - begin)
      fail(path, where + " do not match shape " + shape_str(*e.shape) + " of " + dtype_name(*e.dtype) + " (" +
                     (overflow ? std::string("over 2^64") : std::to_string(bytes)) + " bytes)");
    if (end > data_size)
      fail(path, where + " run past the end of the data (" + std::to_string(data_size) + " bytes; is the file truncated?)");
    if (begin != end) ranges.push_back({begin, end, &name});  // empty tensors overlap nothing
  }
  std::sort(ranges.begin(), ranges.end(), [](const Range& a, const Range& b) { return a.begin < b.begin; });
  for (size_t i = 1; i < ranges.size(); ++i) {
    const Range &a = ranges[i - 1], &b = ranges[i];
    if (b.begin < a.end)
      fail(path, "tensors " + quote(*a.name) + " and " + quote(*b.name) + " overlap: data_offsets " +
                     offsets_str(a.begin, a.end) + " and " + offsets_str(b.begin, b.end));
  }

  File out;
  out.metadata = std::move(parser.metadata);
  std::vector<char> raw;
  for (const auto& [name, e] : parser.entries) {
    const auto [begin, end] = *e.offsets;
    const uint64_t bytes = end - begin;
    if (*e.dtype == DType::I64 && int64s == Int64s::Exact) {
      Int64Tensor t{*e.shape, std::vector<int64_t>(size_t(bytes / 8))};
      read_at(path, f.fd, t.data.data(), bytes, data_start + begin);
      out.int64_tensors.emplace(name, std::move(t));
      continue;
    }
    HostTensor t;
    t.shape = *e.shape;
    t.data.resize(size_t(bytes / dtype_size(*e.dtype)));
    if (*e.dtype == DType::F32) {
      read_at(path, f.fd, t.data.data(), bytes, data_start + begin);
    } else {
      raw.resize(size_t(bytes));
      read_at(path, f.fd, raw.data(), bytes, data_start + begin);
      switch (*e.dtype) {
        case DType::F64: convert<double>(raw, t.data); break;
        case DType::I64: convert<int64_t>(raw, t.data); break;
        case DType::I32: convert<int32_t>(raw, t.data); break;
        case DType::F32: break;
      }
    }
    out.tensors.emplace(name, std::move(t));
  }
  return out;
}

void write(const std::filesystem::path& path, const File& f) {
  json header = json::object();
  uint64_t offset = 0;
  auto add = [&](const std::string& name, const std::vector<int64_t>& shape, size_t values, DType dtype) {
    if (name == "__metadata__") fail(path, "a tensor cannot be named \"__metadata__\"");
    if (header.contains(name)) fail(path, "tensor " + quote(name) + " is both an F32 and an I64 tensor");
    uint64_t numel = 1;
    bool overflow = false;
    for (int64_t d : shape) {
      if (d < 0) fail(path, "tensor " + quote(name) + ": negative dimension in shape " + shape_str(shape));
      overflow = overflow || __builtin_mul_overflow(numel, uint64_t(d), &numel);
    }
    if (std::find(shape.begin(), shape.end(), 0) != shape.end()) numel = 0, overflow = false;
    if (overflow || numel != values)
      fail(path, "tensor " + quote(name) + ": shape " + shape_str(shape) + " has " + std::to_string(numel) +
                     " elements but the data has " + std::to_string(values));
    const uint64_t bytes = numel * dtype_size(dtype);
    header[name] = {{"dtype", dtype_name(dtype)}, {"shape", shape}, {"data_offsets", {offset, offset + bytes}}};
    offset += bytes;
  };
  // The 8-byte values first, as the reference writer orders by dtype size: with the header
  // 8-aligned, every tensor then starts aligned to its element size.
  for (const auto& [name, t] : f.int64_tensors) add(name, t.shape, t.data.size(), DType::I64);
  for (const auto& [name, t] : f.tensors) add(name, t.shape, t.data.size(), DType::F32);
  if (!f.metadata.empty()) header["__metadata__"] = f.metadata;
  std::string text;
  try {
    text = header.dump();
  } catch (const json::exception&) {
    fail(path, "a tensor name or metadata string is not valid UTF-8");
  }
  text.resize((text.size() + 7) / 8 * 8, ' ');  // as the reference writer does: data starts 8-aligned
  unsigned char len_bytes[8];
  for (int i = 0; i < 8; ++i) len_bytes[i] = static_cast<unsigned char>(uint64_t(text.size()) >> (8 * i));

  // A temporary file beside the target, renamed over it once it is complete and on disk.
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  static std::atomic<uint64_t> counter{0};
  std::filesystem::path tmp;
  Fd out;
  for (int attempt = 0; out.fd < 0; ++attempt) {
    std::string name = ".";  // appended piece by piece: GCC 12 warns wrongly (-Wrestrict) about "." + string
    name += path.filename().string();
    name += ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter.fetch_add(1)) + "-" + std::to_string(std::random_device{}());
    tmp = dir / name;
    out.fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (out.fd < 0 && (errno != EEXIST || attempt > 100))
      fail(path, "cannot create " + tmp.filename().string() + " in " + dir.string() + ": " + std::strerror(errno));
  }
  try {
    write_all(out.fd, len_bytes, 8);
    write_all(out.fd, text.data(), text.size());
    for (const auto& [name, t] : f.int64_tensors) write_all(out.fd, t.data.data(), t.data.size() * sizeof(int64_t));
    for (const auto& [name, t] : f.tensors) write_all(out.fd, t.data.data(), t.data.size() * sizeof(float));
    if (::fsync(out.fd) != 0) throw std::system_error(errno, std::generic_category());
    int fd = out.fd;
    out.fd = -1;
    if (::close(fd) != 0) throw std::system_error(errno, std::generic_category());
    if (::rename(tmp.c_str(), path.c_str()) != 0) throw std::system_error(errno, std::generic_category());
  } catch (const std::system_error& e) {
    ::unlink(tmp.c_str());
    fail(path, std::string("cannot write: ") + std::strerror(e.code().value()));
  }
  // The rename itself reaches the disk with the directory; best effort.
  Fd d;
  d.fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (d.fd >= 0) ::fsync(d.fd);
}

}  // namespace nvs::safetensors
