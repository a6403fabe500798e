// MATLAB Level 5 MAT files (MathWorks, "MAT-File Format", Level 5): a 128-byte header (text,
// subsystem offset, version 0x0100, endian indicator "IM" / "MI"), then data elements, each an
// 8-byte tag (type, byte count) and its data padded to 8 bytes; or, in the "small data element"
// format, a 4-byte tag (byte count in the upper 16 bits of the type word) with up to 4 bytes of
// data. A variable is an miMATRIX element (array flags, dimensions, name, real part[, imaginary
// part]); MATLAB -v7 wraps each in an miCOMPRESSED element (a zlib stream holding it).
#include "mat_file.hpp"

#include <zlib.h>

#include <bit>
#include <fstream>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "engine/error.hpp"

namespace nvs::data {

namespace fs = std::filesystem;

namespace {

enum DataType : uint32_t {
  miINT8 = 1, miUINT8 = 2, miINT16 = 3, miUINT16 = 4, miINT32 = 5, miUINT32 = 6, miSINGLE = 7, miDOUBLE = 9,
  miINT64 = 12, miUINT64 = 13, miMATRIX = 14, miCOMPRESSED = 15,
};
// Array classes (the low byte of the array flags); mxDOUBLE_CLASS .. mxUINT64_CLASS are numeric.
constexpr uint32_t kFirstNumericClass = 6, kLastNumericClass = 15, kSparseClass = 5;
constexpr uint32_t kComplexFlag = 0x0800;

constexpr size_t kHeaderBytes = 128;
constexpr uint64_t kMaxFileBytes = 1ull << 31;
constexpr uint64_t kMaxElementBytes = 1ull << 31;  // one decompressed variable
// Deflate expands at most ~1032 to 1: a claimed size beyond that is refused before allocating.
constexpr uint64_t kMaxDeflateRatio = 1100;
constexpr int64_t kMaxDim = 1024;

using Bytes = std::span<const uint8_t>;

// Bytes per value of a numeric data type; 0 for the others.
size_t value_bytes(uint32_t type) {
  switch (type) {
    case miINT8: case miUINT8: return 1;
    case miINT16: case miUINT16: return 2;
    case miINT32: case miUINT32: case miSINGLE: return 4;
    case miDOUBLE: case miINT64: case miUINT64: return 8;
    default: return 0;
  }
}

struct Element {
  uint32_t type = 0;
  Bytes data;
  size_t end = 0;  // where the next element starts
};

class MatReader {
 public:
  MatReader(std::string file, bool big_endian) : file_(std::move(file)), big_endian_(big_endian) {}

  uint64_t unsigned_at(const uint8_t* p, size_t n) const {
    uint64_t v = 0;
    for (size_t i = 0; i < n; ++i) v |= uint64_t(p[big_endian_ ? n - 1 - i : i]) << (8 * i);
    return v;
  }
  uint32_t u32(const uint8_t* p) const { return uint32_t(unsigned_at(p, 4)); }

  // The value of a numeric data type at p.
  double value(const uint8_t* p, uint32_t type) const {
    uint64_t raw = unsigned_at(p, value_bytes(type));
    switch (type) {
      case miINT8: return double(int8_t(raw));
      case miINT16: return double(int16_t(raw));
      case miINT32: return double(int32_t(raw));
      case miINT64: return double(int64_t(raw));
      case miSINGLE: return double(std::bit_cast<float>(uint32_t(raw)));
      case miDOUBLE: return std::bit_cast<double>(raw);
      default: return double(raw);  // the unsigned types
    }
  }

  Error error(const std::string& what) const { return Error(file_ + ": " + what); }

  // The element whose tag starts at `offset` in `buf`; `where` names buf in messages.
  Element element(Bytes buf, size_t offset, const std::string& where) const {
    auto at = [&] { return "element at byte " + std::to_string(offset) + where; };
    if (buf.size() - offset < 8) throw error("truncated: " + at() + " has " + std::to_string(buf.size() - offset) + " of its 8 tag bytes");
    uint32_t word = u32(buf.data() + offset);
    Element e;
    if (word >> 16) {  // small data element: the data are in the tag's second word
      e.type = word & 0xffff;
      size_t bytes = word >> 16;
      if (bytes > 4) throw error(at() + ": corrupt small element of " + std::to_string(bytes) + " bytes (4 at most)");
      e.data = buf.subspan(offset + 4, bytes);
      e.end = offset + 8;
      return e;
    }
    e.type = word;
    uint64_t bytes = u32(buf.data() + offset + 4);
    if (bytes > buf.size() - offset - 8)
      throw error("truncated: " + at() + " holds " + std::to_string(bytes) + " bytes, " + std::to_string(buf.size() - offset - 8) + " follow");
    e.data = buf.subspan(offset + 8, bytes);
    // Data are padded to 8 bytes, except compressed ones; a final pad may be missing.
    uint64_t padded = e.type == miCOMPRESSED ? bytes : (bytes + 7) / 8 * 8;
    e.end = size_t(std::min<uint64_t>(offset + 8 + padded, buf.size()));
    return e;
  }

  // The one element a miCOMPRESSED element holds, decompressed.
  std::vector<uint8_t> inflate_element(Bytes compressed, size_t offset) const {
    const std::string where = "compressed element at byte " + std::to_string(offset);
    z_stream zs{};
    if (inflateInit(&zs) != Z_OK) throw error(where + ": zlib initialisation failed");
    struct End {
      z_stream* zs;
      ~End() { inflateEnd(zs); }
    } end{&zs};
    zs.next_in = const_cast<Bytef*>(compressed.data());
    zs.avail_in = uInt(compressed.size());  // < 4 GiB: an element's size is 32 bits
    // Inflates up to `size` bytes to `from`, fewer where the stream ends; zlib's return code.
    auto inflate_into = [&](uint8_t* from, size_t size) {
      zs.next_out = from;
      zs.avail_out = uInt(size);
      int rc = Z_OK;
      while (zs.avail_out > 0 && rc == Z_OK) rc = inflate(&zs, Z_NO_FLUSH);
      if (rc != Z_OK && rc != Z_STREAM_END && !(rc == Z_BUF_ERROR && zs.avail_in == 0))
        throw error(where + ": corrupt compressed data (" + (zs.msg ? zs.msg : "zlib error " + std::to_string(rc)) + ")");
      return rc;
    };
    std::vector<uint8_t> out(8);
    auto fill = [&](size_t from) {
      inflate_into(out.data() + from, out.size() - from);
      if (zs.avail_out > 0)
        throw error("truncated: " + where + " decompresses to " + std::to_string(out.size() - zs.avail_out) + " of " + std::to_string(out.size()) + " bytes");
    };
    fill(0);  // the tag tells the size of the rest
    uint32_t word = u32(out.data());
    uint64_t bytes = (word >> 16) ? 0 : u32(out.data() + 4);
    if (bytes > kMaxElementBytes) throw error(where + ": holds an element of " + std::to_string(bytes) + " bytes, over the limit of " + mib(kMaxElementBytes));
    if (bytes > kMaxDeflateRatio * compressed.size())
      throw error(where + ": corrupt: claims " + std::to_string(bytes) + " bytes from " + std::to_string(compressed.size()) + " compressed, more than deflate expands to");
    out.resize(8 + size_t(bytes));
    fill(8);
    // The stream must end here: its checksum comes last, so corrupt data are caught even where
    // they still decompressed to the right length.
    uint8_t extra;
    int rc = inflate_into(&extra, 1);
    if (rc != Z_STREAM_END || zs.avail_out == 0)
      throw error(zs.avail_out == 0 ? where + ": corrupt: more data than the one element it holds" : "truncated: " + where + " ends before its checksum");
    return out;
  }

  // The voxels when `matrix` (an miMATRIX element's data) is the variable named 'voxel';
  // nullopt for any other variable, whose name goes to `names`.
  std::optional<VoxelGrid> voxels_of(Bytes matrix, const std::string& where, std::vector<std::string>& names) const {
    Element flags = element(matrix, 0, where);
    if (flags.type != miUINT32 || flags.data.size() != 8) throw error("corrupt array flags" + where);
    Element dims = element(matrix, flags.end, where);
    if (dims.type != miINT32 || dims.data.size() % 4 != 0 || dims.data.size() < 8) throw error("corrupt dimensions" + where);
    Element name_element = element(matrix, dims.end, where);
    if (name_element.type != miINT8) throw error("corrupt variable name" + where);
    std::string name(name_element.data.begin(), name_element.data.end());
    if (name != "voxel") {
      names.push_back(name);
      return std::nullopt;
    }
    uint32_t flag_word = u32(flags.data.data()), array_class = flag_word & 0xff;
    if (array_class == kSparseClass) throw error("'voxel' is a sparse array; a full numeric or logical array expected");
    if (array_class < kFirstNumericClass || array_class > kLastNumericClass)
      throw error("'voxel' is not a numeric or logical array (class " + std::to_string(array_class) + ")");
    if (flag_word & kComplexFlag) throw error("'voxel' is a complex array");

    std::vector<int64_t> shape;
    for (size_t i = 0; i < dims.data.size(); i += 4) shape.push_back(int32_t(u32(dims.data.data() + i)));
    std::string shape_text;
    for (int64_t s : shape) {
      if (!shape_text.empty()) shape_text += 'x';
      shape_text += std::to_string(s);
    }
    if (shape.size() != 3 || shape[0] != shape[1] || shape[1] != shape[2] || shape[0] < 1 || shape[0] > kMaxDim)
      throw error("'voxel' is " + shape_text + ", a cubic 3-D array of at most " + std::to_string(kMaxDim) + "^3 expected");
    const int dim = int(shape[0]);
    const size_t cells = size_t(dim) * dim * dim;

    Element real = element(matrix, name_element.end, where);
    size_t bytes_per_value = value_bytes(real.type);
    if (bytes_per_value == 0) throw error("'voxel' data has type " + std::to_string(real.type) + ", not a numeric MAT type");
    if (real.data.size() != cells * bytes_per_value)
      throw error("'voxel' is " + shape_text + " but its data hold " + std::to_string(real.data.size() / bytes_per_value) + " values");

    VoxelGrid grid = VoxelGrid::empty(dim);
    for (size_t n = 0; n < cells; ++n) {
      if (!(value(real.data.data() + n * bytes_per_value, real.type) > 0.5)) continue;
      // Column-major voxel(i, j, k) at n = i + D (j + D k); our (x, y, z) = (i, k, D - 1 - j).
      int i = int(n % dim), j = int(n / dim % dim), k = int(n / (size_t(dim) * dim));
      grid.occupied[grid.index(i, k, dim - 1 - j)] = 1;
    }
    return grid;
  }

 private:
  std::string file_;
  bool big_endian_;
};

std::vector<uint8_t> read_file(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw Error(path.string() + ": no such file");
  uint64_t size = fs::file_size(path, ec);
  if (ec) throw Error(path.string() + ": " + ec.message());
  if (size > kMaxFileBytes) throw Error(path.string() + ": " + mib(size) + ", over the MAT file limit of " + mib(kMaxFileBytes));
  std::vector<uint8_t> bytes(size);
  std::ifstream in(path, std::ios::binary);
  in.read(reinterpret_cast<char*>(bytes.data()), std::streamsize(size));
  if (!in || uint64_t(in.gcount()) != size) throw Error(path.string() + ": read failed");
  return bytes;
}

}  // namespace

VoxelGrid read_mat_voxels(const fs::path& path) {
  const std::string file = path.string();
  std::vector<uint8_t> bytes = read_file(path);
  if (bytes.size() < kHeaderBytes) throw Error(file + ": truncated: " + std::to_string(bytes.size()) + " bytes, shorter than a MAT file's 128-byte header");
  bool big_endian;
  if (bytes[126] == 'I' && bytes[127] == 'M') big_endian = false;
  else if (bytes[126] == 'M' && bytes[127] == 'I') big_endian = true;
  else throw Error(file + ": not a MATLAB Level 5 MAT file (no 'IM' or 'MI' endian indicator at byte 126)");
  MatReader mat(file, big_endian);
  uint64_t version = mat.unsigned_at(bytes.data() + 124, 2);
  if (version == 0x0200) throw Error(file + ": a MATLAB 7.3 MAT file (HDF5), not supported: save it with -v7");
  if (version != 0x0100) throw Error(file + ": MAT file version " + std::to_string(version) + ", 0x0100 (Level 5) expected");

  std::vector<std::string> names;
  Bytes all(bytes);
  for (size_t offset = kHeaderBytes; offset < all.size();) {
    Element e = mat.element(all, offset, "");
    std::optional<VoxelGrid> grid;
    if (e.type == miCOMPRESSED) {
      std::vector<uint8_t> inner = mat.inflate_element(e.data, offset);
      std::string where = " in the compressed element at byte " + std::to_string(offset);
      Element variable = mat.element(inner, 0, where);
      if (variable.type == miMATRIX) grid = mat.voxels_of(variable.data, where, names);
    } else if (e.type == miMATRIX) {
      grid = mat.voxels_of(e.data, " in the variable at byte " + std::to_string(offset), names);
    }
    if (grid) return std::move(*grid);
    offset = e.end;
  }
  std::string found;
  for (const auto& n : names) {
    if (!found.empty()) found += ", ";
    found += quote(n, 40);
  }
  throw Error(file + ": no variable named 'voxel' (" + (found.empty() ? "no variables" : "variables: " + found) + ")");
}

}  // namespace nvs::data
