// binvox files (https://www.patrickmin.com/binvox/binvox.html): an ASCII header "#binvox 1",
// "dim D D D", "translate tx ty tz", "scale s", "data", then (value, count) byte pairs with
// count 1..255 over the voxels in x, z, y order (y fastest). The header lines are read in any
// order, as binvox's own reader does; only cubic grids are accepted, as ShapeNetVox32 has.
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>

#include "engine/error.hpp"
#include "file_io.hpp"
#include "voxels.hpp"

namespace nvs::data {

namespace fs = std::filesystem;

namespace {

constexpr int kMaxDim = 1024;
constexpr size_t kMaxHeaderLine = 1024;

struct FileCloser {
  void operator()(FILE* f) const { std::fclose(f); }
};
using File = std::unique_ptr<FILE, FileCloser>;

// One header line without its "\n" (or "\r\n"); false at the end of the file.
bool read_line(FILE* f, std::string& line, const std::string& where) {
  line.clear();
  int c;
  while ((c = std::fgetc(f)) != EOF && c != '\n') {
    if (line.size() == kMaxHeaderLine) throw Error(where + ": a header line is over " + std::to_string(kMaxHeaderLine) + " bytes, not a binvox file");
    line += char(c);
  }
  if (!line.empty() && line.back() == '\r') line.pop_back();
  return c != EOF || !line.empty();
}

// The position in memory (x, y, z order) of the n-th voxel of the file (x, z, y order).
inline size_t memory_index(uint64_t n, uint64_t dim) {
  uint64_t x = n / (dim * dim), z = n / dim % dim, y = n % dim;
  return size_t((x * dim + y) * dim + z);
}

// Decodes the (value, count) runs after the header into `occupied`, or only checks them when
// it is null (a file too short to hold the grid is refused without allocating it).
void decode_runs(FILE* f, int dim, uint8_t* occupied, const std::string& where) {
  const uint64_t total = uint64_t(dim) * dim * dim;
  uint64_t n = 0;
  unsigned char buffer[1 << 16];
  int value = -1;  // of a pair whose count is in the next buffer
  while (n < total) {
    size_t got = std::fread(buffer, 1, sizeof buffer, f);
    if (got == 0) break;
    for (size_t i = 0; i < got && n < total; ++i) {
      if (value < 0) {
        value = buffer[i];
        if (value > 1) throw Error(where + ": voxel value " + std::to_string(value) + " at voxel " + std::to_string(n) + " (0 or 1 expected)");
        continue;
      }
      const unsigned count = buffer[i];
      if (count == 0) throw Error(where + ": a run of length 0 at voxel " + std::to_string(n));
      if (n + count > total)
        throw Error(where + ": the runs cover more than the " + std::to_string(total) + " voxels of a " + std::to_string(dim) + "^3 grid");
      if (occupied && value)
        for (uint64_t end = n + count; n < end; ++n) occupied[memory_index(n, uint64_t(dim))] = 1;
      else
        n += count;
      value = -1;
    }
  }
  if (n < total) throw Error(where + ": data ends after " + std::to_string(n) + " of " + std::to_string(total) + " voxels");
}

}  // namespace

VoxelGrid read_binvox(const fs::path& path) {
  const std::string where = path.string();
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw Error(where + ": no such file");
  File f(std::fopen(path.c_str(), "rb"));
  if (!f) throw Error(where + ": cannot open (" + std::strerror(errno) + ")");

  std::string line;
  if (!read_line(f.get(), line, where) || line.rfind("#binvox", 0) != 0)
    throw Error(where + ": not a binvox file (it does not start with '#binvox')");
  int dim = 0;
  bool has_translate = false, has_scale = false;
  VoxelGrid grid;
  while (true) {
    if (!read_line(f.get(), line, where)) throw Error(where + ": the header ends before its 'data' line");
    std::vector<std::string_view> words = split_words(line);
    if (words.empty()) continue;
    auto floats = [&](size_t n) {
      std::vector<float> values;
      for (size_t i = 1; i < words.size(); ++i) {
        float v;
        if (!parse_float(words[i], v) || !std::isfinite(v)) throw Error(where + ": cannot read " + quote(words[i]) + " in the header line " + quote(line));
        values.push_back(v);
      }
      if (values.size() != n) throw Error(where + ": the header line " + quote(line) + " needs " + std::to_string(n) + " numbers");
      return values;
    };
    if (words[0] == "data") break;
    if (words[0] == "dim") {
      std::vector<int64_t> d;
      for (size_t i = 1; i < words.size(); ++i) {
        int64_t v;
        if (!parse_int(words[i], v)) throw Error(where + ": cannot read " + quote(words[i]) + " in the header line " + quote(line));
        d.push_back(v);
      }
      if (d.size() != 3) throw Error(where + ": the header line " + quote(line) + " needs 3 dimensions");
      if (d[0] != d[1] || d[1] != d[2]) throw Error(where + ": only cubic grids are supported (" + quote(line) + ")");
      if (d[0] < 1 || d[0] > kMaxDim) throw Error(where + ": grid size " + std::to_string(d[0]) + " is out of range (1 to " + std::to_string(kMaxDim) + ")");
      dim = int(d[0]);
    } else if (words[0] == "translate") {
      std::vector<float> t = floats(3);
      grid.translate = {t[0], t[1], t[2]};
      has_translate = true;
    } else if (words[0] == "scale") {
      grid.scale = floats(1)[0];
      if (!(grid.scale > 0)) throw Error(where + ": the scale must be positive (" + quote(line) + ")");
      has_scale = true;
    } else {
      throw Error(where + ": unknown header line " + quote(line, 40));
    }
  }
  if (!dim) throw Error(where + ": the header has no 'dim' line");
  if (!has_translate) throw Error(where + ": the header has no 'translate' line");
  if (!has_scale) throw Error(where + ": the header has no 'scale' line");

  // Every pair covers at most 255 voxels: a file shorter than that cannot hold the grid.
  const uint64_t total = uint64_t(dim) * dim * dim, data_start = uint64_t(std::ftell(f.get()));
  const uint64_t size = fs::file_size(path, ec);
  if (!ec && size < data_start + 2 * ((total + 254) / 255)) {
    decode_runs(f.get(), dim, nullptr, where);  // the data ends early: this says where
    std::fseek(f.get(), long(data_start), SEEK_SET);
  }
  grid.dim = dim;
  grid.occupied.assign(total, 0);
  decode_runs(f.get(), dim, grid.occupied.data(), where);
  return grid;
}

void write_binvox(const VoxelGrid& grid, const fs::path& path) {
  const uint64_t dim = uint64_t(std::max(grid.dim, 0)), total = dim * dim * dim;
  if (grid.dim < 1 || grid.dim > kMaxDim || grid.occupied.size() != total)
    throw Error(path.string() + ": cannot write a grid of size " + std::to_string(grid.dim) + " with " + std::to_string(grid.occupied.size()) + " cells");
  std::string out = "#binvox 1\ndim " + std::to_string(dim) + " " + std::to_string(dim) + " " + std::to_string(dim) + "\n";
  append_line(out, "translate", {grid.translate.x, grid.translate.y, grid.translate.z});
  append_line(out, "scale", {grid.scale});
  out += "data\n";
  for (uint64_t n = 0; n < total;) {
    const uint8_t value = grid.occupied[memory_index(n, dim)] ? 1 : 0;
    unsigned count = 0;
    for (; n < total && count < 255 && (grid.occupied[memory_index(n, dim)] ? 1 : 0) == value; ++n) ++count;
    out += char(value);
    out += char(count);
  }
  write_file_atomically(path, out);
}

}  // namespace nvs::data
