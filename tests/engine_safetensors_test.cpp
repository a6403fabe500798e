// safetensors read/write on the host: round trips, and one-line refusals of broken files.
#include "engine/safetensors.hpp"

#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

#include "engine/error.hpp"

using namespace nvs;
namespace st = nvs::safetensors;
namespace fs = std::filesystem;

namespace {

// A fresh directory per test case, removed afterwards.
struct TempDir {
  fs::path path;
  TempDir() {
    static int n = 0;
    path = fs::temp_directory_path() / ("nvs-safetensors-test-" + std::to_string(::getpid()) + "-" + std::to_string(n++));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  fs::path operator/(const std::string& name) const { return path / name; }
};

std::string le64(uint64_t v) {
  std::string s(8, '\0');
  for (int i = 0; i < 8; ++i) s[size_t(i)] = char((v >> (8 * i)) & 0xff);
  return s;
}

void write_bytes(const fs::path& p, const std::string& bytes) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f.write(bytes.data(), std::streamsize(bytes.size()));
  REQUIRE(f.good());
}

// A file with this JSON header (its length written in front) and `data_bytes` bytes of data.
fs::path raw_file(const TempDir& dir, const std::string& header, size_t data_bytes, const std::string& name = "x.safetensors") {
  fs::path p = dir / name;
  write_bytes(p, le64(header.size()) + header + std::string(data_bytes, '\0'));
  return p;
}

std::string read_bytes(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

template <typename T>
std::string bytes_of(std::initializer_list<T> values) {
  std::string s;
  for (T v : values) s.append(reinterpret_cast<const char*>(&v), sizeof v);
  return s;
}

bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0);
}

// The message read() throws for `header` + `data_bytes` zero bytes, or "" if it reads fine.
std::string read_error(const TempDir& dir, const std::string& header, size_t data_bytes) {
  try {
    st::read(raw_file(dir, header, data_bytes));
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("safetensors round-trips tensors and metadata bit for bit", "[safetensors]") {
  TempDir dir;
  st::File f;
  f.tensors["weight"] = {{2, 3}, {1.5f, -2.0f, 0.0f, -0.0f, 1e-38f, 3.4e38f}};
  f.tensors["special"] = {{3}, {std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity(),
                                std::numeric_limits<float>::quiet_NaN()}};
  f.tensors["scalar"] = {{}, {42.0f}};
  f.tensors["empty"] = {{0, 4}, {}};
  f.tensors["a.b/c d"] = {{1, 1, 1, 1, 2}, {7.0f, 8.0f}};
  f.metadata = {{"op", "conv3d"}, {"stride", "2"}, {"list", "1,2,2"}, {"quote\"and\nnewline", "ünïcödé"}};
  const fs::path p = dir / "model.safetensors";
  st::write(p, f);

  st::File g = st::read(p);
  CHECK(g.metadata == f.metadata);
  REQUIRE(g.tensors.size() == f.tensors.size());
  for (const auto& [name, t] : f.tensors) {
    INFO(name);
    REQUIRE(g.tensors.count(name));
    CHECK(g.tensors[name].shape == t.shape);
    CHECK(same_bits(g.tensors[name].data, t.data));
  }

  // The layout others' readers expect: an 8-aligned header naming F32 tensors.
  std::string bytes = read_bytes(p);
  uint64_t n = 0;
  std::memcpy(&n, bytes.data(), 8);
  CHECK(n % 8 == 0);
  CHECK(bytes.size() == 8 + n + 4 * (6 + 3 + 1 + 0 + 2));
  CHECK(bytes.substr(8, n).find("\"dtype\":\"F32\"") != std::string::npos);

  // No metadata: none written, none read.
  st::File h;
  h.tensors["x"] = {{1}, {1.0f}};
  st::write(p, h);
  CHECK(read_bytes(p).find("__metadata__") == std::string::npos);
  st::File back = st::read(p);
  CHECK(back.metadata.empty());
  CHECK(back.tensors.at("x").data == std::vector<float>{1.0f});

  // An empty file set is a valid file.
  st::write(p, st::File{});
  CHECK(st::read(p).tensors.empty());
}

TEST_CASE("safetensors reads F64, I64 and I32 as float", "[safetensors]") {
  TempDir dir;
  std::string data = bytes_of<double>({0.25, -1e300}) + bytes_of<int64_t>({-3, int64_t(1) << 40}) +
                     bytes_of<int32_t>({7, -2147483647 - 1}) + bytes_of<float>({0.5f});
  std::string header =
      R"({"d":{"dtype":"F64","shape":[2],"data_offsets":[0,16]},)"
      R"("l":{"dtype":"I64","shape":[1,2],"data_offsets":[16,32]},)"
      R"("i":{"dtype":"I32","shape":[2,1],"data_offsets":[32,40]},)"
      R"("f":{"dtype":"F32","shape":[],"data_offsets":[40,44]},"__metadata__":{"k":"v"}})";
  fs::path p = dir / "mixed.safetensors";
  write_bytes(p, le64(header.size()) + header + data);
  st::File f = st::read(p);
  CHECK(f.metadata.at("k") == "v");
  CHECK(f.tensors.at("d").data == std::vector<float>{0.25f, -std::numeric_limits<float>::infinity()});
  CHECK(f.tensors.at("l").shape == std::vector<int64_t>{1, 2});
  CHECK(f.tensors.at("l").data == std::vector<float>{-3.0f, 1099511627776.0f});
  CHECK(f.tensors.at("i").data == std::vector<float>{7.0f, -2147483648.0f});
  CHECK(f.tensors.at("f").shape.empty());
  CHECK(f.tensors.at("f").data == std::vector<float>{0.5f});
}

TEST_CASE("safetensors writes I64 tensors and reads them back exactly", "[safetensors]") {
  TempDir dir;
  st::File f;
  f.tensors["w"] = {{3}, {1.0f, 2.0f, 3.0f}};  // 12 bytes: an I64 after it would sit 4 bytes off
  f.int64_tensors["bn.num_batches_tracked"] = {{}, {(int64_t(1) << 53) + 1}};  // no float holds it
  f.int64_tensors["ids"] = {{2, 2}, {-1, INT64_MIN, INT64_MAX, 0}};
  f.int64_tensors["none"] = {{0}, {}};
  const fs::path p = dir / "mixed.safetensors";
  st::write(p, f);

  st::File exact = st::read(p, st::Int64s::Exact);
  CHECK(exact.tensors.size() == 1);
  CHECK(same_bits(exact.tensors.at("w").data, f.tensors["w"].data));
  REQUIRE(exact.int64_tensors.size() == 3);
  for (const auto& [name, t] : f.int64_tensors) {
    INFO(name);
    CHECK(exact.int64_tensors.at(name).shape == t.shape);
    CHECK(exact.int64_tensors.at(name).data == t.data);
  }
  // By default I64 reads as float, as every other dtype.
  st::File as_float = st::read(p);
  CHECK(as_float.int64_tensors.empty());
  CHECK(as_float.tensors.at("ids").data == std::vector<float>{-1.0f, -0x1p63f, 0x1p63f, 0.0f});
  CHECK(as_float.tensors.at("bn.num_batches_tracked").shape.empty());

  // The header says I64, and every tensor starts aligned to its element size.
  std::string bytes = read_bytes(p);
  uint64_t n = 0;
  std::memcpy(&n, bytes.data(), 8);
  const auto header = nlohmann::json::parse(bytes.substr(8, n));
  CHECK(header.at("ids").at("dtype") == "I64");
  CHECK(header.at("w").at("dtype") == "F32");
  for (const auto& name : {"bn.num_batches_tracked", "ids"}) CHECK(header.at(name).at("data_offsets")[0].get<uint64_t>() % 8 == 0);
  CHECK(bytes.size() == 8 + n + 8 * (1 + 4) + 4 * 3);

  // A name in both maps, and an I64 shape that does not fit its data, are refused.
  f.int64_tensors["w"] = {{1}, {7}};
  CHECK_THROWS_WITH(st::write(p, f), p.string() + ": tensor 'w' is both an F32 and an I64 tensor");
  f.int64_tensors.erase("w");
  f.int64_tensors["ids"].shape = {3};
  CHECK_THROWS_WITH(st::write(p, f), Catch::Contains("tensor 'ids': shape 3 has 3 elements but the data has 4"));
  CHECK(st::read(p, st::Int64s::Exact).int64_tensors.at("ids").data.size() == 4);  // the file is untouched
}

TEST_CASE("safetensors writes atomically and refuses bad tensors", "[safetensors]") {
  TempDir dir;
  const fs::path p = dir / "ckpt.safetensors";
  st::File f;
  f.tensors["w"] = {{2}, {1.0f, 2.0f}};
  st::write(p, f);
  f.tensors["w"] = {{3}, {3.0f, 4.0f, 5.0f}};
  st::write(p, f);  // over an existing file
  CHECK(st::read(p).tensors.at("w").data == std::vector<float>{3.0f, 4.0f, 5.0f});

  st::File bad;
  bad.tensors["w"] = {{2, 3}, std::vector<float>(5)};
  CHECK_THROWS_WITH(st::write(p, bad), Catch::StartsWith(p.string() + ": ") && Catch::Contains("tensor 'w'") &&
                                           Catch::Contains("shape 2x3 has 6 elements but the data has 5"));
  bad.tensors["w"] = {{-1, 2}, std::vector<float>(2)};
  CHECK_THROWS_WITH(st::write(p, bad), Catch::Contains("negative dimension"));
  bad.tensors.clear();
  bad.tensors["__metadata__"] = {{1}, {1.0f}};
  CHECK_THROWS_WITH(st::write(p, bad), Catch::Contains("cannot be named"));
  bad.tensors.clear();
  bad.metadata["k"] = "\xff\xfe";
  CHECK_THROWS_WITH(st::write(p, bad), Catch::Contains("not valid UTF-8"));
  CHECK_THROWS_WITH(st::write(dir / "no-such-dir" / "x.safetensors", f), Catch::Contains("no-such-dir") && Catch::Contains("cannot create"));

  // The failed writes left the old file as it was, and no temporary files behind.
  CHECK(st::read(p).tensors.at("w").data == std::vector<float>{3.0f, 4.0f, 5.0f});
  CHECK(std::distance(fs::directory_iterator(dir.path), fs::directory_iterator()) == 1);
}

TEST_CASE("safetensors refuses broken files with one-line messages", "[safetensors]") {
  TempDir dir;
  const std::string path = (dir / "x.safetensors").string();
  auto tensor = [](const std::string& name, const std::string& dtype, const std::string& shape, const std::string& offsets) {
    return "\"" + name + "\":{\"dtype\":\"" + dtype + "\",\"shape\":" + shape + ",\"data_offsets\":" + offsets + "}";
  };

  SECTION("missing, short, and with impossible header lengths") {
    CHECK_THROWS_WITH(st::read(dir / "none.safetensors"), Catch::Contains("none.safetensors: cannot open: No such file"));
    write_bytes(dir / "x.safetensors", "abc");
    CHECK_THROWS_WITH(st::read(dir / "x.safetensors"), path + ": file is 3 bytes, too short for the 8-byte header length");
    write_bytes(dir / "x.safetensors", le64(9999999) + std::string(112, ' '));
    CHECK_THROWS_WITH(st::read(dir / "x.safetensors"), path + ": header length 9999999 exceeds file size 120");
    write_bytes(dir / "x.safetensors", le64(~uint64_t(0)) + "{}");
    CHECK_THROWS_WITH(st::read(dir / "x.safetensors"), Catch::Contains("header length 18446744073709551615 is over the limit of 100000000 bytes"));
    write_bytes(dir / "x.safetensors", le64(100'000'001) + "{}");
    CHECK_THROWS_WITH(st::read(dir / "x.safetensors"), Catch::Contains("over the limit"));
    CHECK_THROWS_WITH(st::read(dir.path), Catch::Contains("not a regular file"));
  }

  SECTION("bad JSON and the wrong JSON") {
    CHECK(read_error(dir, "{\"w\": {", 0) == path + ": header is not valid JSON (at byte 8 of the header)");
    CHECK_THROWS_WITH(st::read(raw_file(dir, "{} trailing", 0)), Catch::Contains("not valid JSON"));
    CHECK_THROWS_WITH(st::read(raw_file(dir, "{\"a\":\"\xff\"}", 0)), Catch::Contains("not valid JSON"));
    CHECK(read_error(dir, "[1, 2]", 0) == path + ": header is not a JSON object");
    CHECK(read_error(dir, "{\"w\": 3}", 0) == path + ": tensor 'w' is a number, not an object");
    CHECK(read_error(dir, "{\"__metadata__\": []}", 0) == path + ": \"__metadata__\" is an array, not an object");
    CHECK(read_error(dir, "{\"__metadata__\": {\"stride\": 2}}", 0) ==
          path + ": __metadata__ value for 'stride' is a number, not a string");
    CHECK(read_error(dir, "{\"__metadata__\": {\"a\": {\"b\": \"c\"}}}", 0) ==
          path + ": __metadata__ value for 'a' is an object, not a string");
    CHECK_THROWS_WITH(st::read(raw_file(dir, "{\"__metadata__\":{},\"__metadata__\":{}}", 0)), Catch::Contains("appears twice"));
    CHECK(read_error(dir, "{" + tensor("w", "F32", "[1]", "[0,4]") + "," + tensor("w", "F32", "[1]", "[4,8]") + "}", 8) ==
          path + ": tensor 'w' is named twice");
    CHECK(read_error(dir, R"({"w":{"dtype":"F32","shape":[1]}})", 4) == path + ": tensor 'w': no \"data_offsets\"");
    CHECK(read_error(dir, R"({"w":{"dtype":"F32","shape":[1],"data_offsets":[0,4],"extra":1}})", 4) ==
          path + ": tensor 'w': unknown field 'extra'");
    CHECK(read_error(dir, R"({"w":{"dtype":"F32","dtype":"F32"}})", 4) == path + ": tensor 'w': field 'dtype' appears twice");
    CHECK(read_error(dir, "{" + tensor("w", "F32", "[1.5]", "[0,4]") + "}", 4) ==
          path + ": tensor 'w': shape holds a non-integer number, not an integer");
    CHECK(read_error(dir, "{" + tensor("w", "F32", "[[1]]", "[0,4]") + "}", 4) ==
          path + ": tensor 'w': shape holds an array, not an integer");
    CHECK(read_error(dir, "{" + tensor("w", "F32", "3", "[0,4]") + "}", 4) == path + ": tensor 'w': shape is a number, not an array");
    CHECK(read_error(dir, "{" + tensor("w", "F32", "[1]", "[0,4,8]") + "}", 8) ==
          path + ": tensor 'w': data_offsets must hold two numbers, not more");
    CHECK(read_error(dir, "{" + tensor("w", "F32", "[1]", "[4]") + "}", 8) ==
          path + ": tensor 'w': data_offsets must hold two numbers, not 1");
    CHECK(read_error(dir, "{" + tensor("w", "F32", "[1]", "[-4,0]") + "}", 8) == path + ": tensor 'w': negative data offset -4");
    // Names from the file stay on one line in messages.
    CHECK(read_error(dir, "{\"a\\nb\": 1}", 0) == path + ": tensor 'a\\x0ab' is a number, not an object");
    // Deep nesting is refused at its first wrong level, not parsed.
    CHECK(read_error(dir, std::string(100000, '[') + std::string(100000, ']'), 0) == path + ": header is not a JSON object");
  }

  SECTION("dtypes, shapes and data_offsets that do not fit") {
    CHECK(read_error(dir, "{" + tensor("w", "Q7", "[1]", "[0,4]") + "}", 4) == path + ": tensor 'w': unknown dtype 'Q7'");
    CHECK(read_error(dir, "{" + tensor("w", "F16", "[2]", "[0,4]") + "}", 4) ==
          path + ": tensor 'w': dtype 'F16' is not supported (only F32, F64, I64 and I32 are)");
    CHECK(read_error(dir, "{" + tensor("w", "F32", "[2,3]", "[0,12]") + "}", 24) ==
          path + ": tensor 'w': data_offsets [0, 12] do not match shape 2x3 of F32 (24 bytes)");
    CHECK(read_error(dir, "{" + tensor("w", "F64", "[2]", "[0,8]") + "}", 16) ==
          path + ": tensor 'w': data_offsets [0, 8] do not match shape 2 of F64 (16 bytes)");
    CHECK(read_error(dir, "{" + tensor("w", "F32", "[2,-3]", "[0,24]") + "}", 24) == path + ": tensor 'w': negative dimension -3 in shape");
    CHECK(read_error(dir, "{" + tensor("w", "F32", "[4294967296,4294967296]", "[0,4]") + "}", 4) ==
          path + ": tensor 'w': data_offsets [0, 4] do not match shape 4294967296x4294967296 of F32 (over 2^64 bytes)");
    CHECK(read_error(dir, "{" + tensor("w", "F32", "[18446744073709551615]", "[0,4]") + "}", 4) ==
          path + ": tensor 'w': dimension 18446744073709551615 is too large");
    CHECK_THROWS_WITH(st::read(raw_file(dir, "{" + tensor("w", "F32", "[1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1]", "[0,4]") + "}", 4)),
                      Catch::Contains("more than 16 dimensions"));
    CHECK(read_error(dir, "{" + tensor("w", "F32", "[1]", "[8,4]") + "}", 8) == path + ": tensor 'w': data_offsets [8, 4] end before they begin");
    CHECK(read_error(dir, "{" + tensor("w", "F32", "[2,3]", "[0,24]") + "}", 20) ==
          path + ": tensor 'w': data_offsets [0, 24] run past the end of the data (20 bytes; is the file truncated?)");
    CHECK(read_error(dir, "{" + tensor("w", "F32", "[1]", "[18446744073709551612,18446744073709551616]") + "}", 4) ==
          path + ": tensor 'w': data_offsets holds a non-integer number, not an integer");  // 2^64 parses as a float
    CHECK(read_error(dir, "{" + tensor("a", "F32", "[3]", "[0,12]") + "," + tensor("b", "F32", "[2]", "[8,16]") + "}", 16) ==
          path + ": tensors 'a' and 'b' overlap: data_offsets [0, 12] and [8, 16]");
    // Empty tensors overlap nothing, and a hole in the data is tolerated.
    CHECK(read_error(dir, "{" + tensor("a", "F32", "[3]", "[0,12]") + "," + tensor("e", "F32", "[0]", "[4,4]") + "," +
                              tensor("b", "F32", "[1]", "[16,20]") + "}",
                     20) == "");
  }

  SECTION("a written file cut short anywhere is refused, never misread") {
    st::File f;
    f.tensors["a"] = {{2, 2}, {1, 2, 3, 4}};
    f.tensors["b"] = {{3}, {5, 6, 7}};
    f.metadata["op"] = "x";
    const fs::path good = dir / "good.safetensors";
    st::write(good, f);
    const std::string bytes = read_bytes(good);
    for (size_t n = 0; n < bytes.size(); ++n) {
      write_bytes(dir / "x.safetensors", bytes.substr(0, n));
      INFO("cut at " << n << " of " << bytes.size());
      CHECK_THROWS_AS(st::read(dir / "x.safetensors"), Error);
    }
    write_bytes(dir / "x.safetensors", bytes.substr(0, bytes.size() - 1));
    CHECK_THROWS_WITH(st::read(dir / "x.safetensors"), Catch::Contains("tensor 'b'") && Catch::Contains("is the file truncated?"));
  }

  SECTION("random corruption throws nvs::Error or reads, never crashes") {
    st::File f;
    f.tensors["weight"] = {{2, 3}, {1, 2, 3, 4, 5, 6}};
    f.tensors["bias"] = {{2}, {7, 8}};
    f.metadata = {{"op", "linear"}};
    const fs::path good = dir / "good.safetensors";
    st::write(good, f);
    const std::string bytes = read_bytes(good);
    std::mt19937 rng(7);
    int refused = 0;
    for (int i = 0; i < 2000; ++i) {
      std::string b = bytes;
      const int flips = 1 + int(rng() % 4);
      for (int k = 0; k < flips; ++k) b[rng() % std::min<size_t>(b.size(), 8 + 160)] = char(rng());
      write_bytes(dir / "x.safetensors", b);
      try {
        st::File g = st::read(dir / "x.safetensors");
        for (const auto& [name, t] : g.tensors) {
          size_t n = 1;
          for (int64_t d : t.shape) n *= size_t(d);
          CHECK(n == t.data.size());
        }
      } catch (const Error& e) {
        ++refused;
        CHECK(std::string(e.what()).find('\n') == std::string::npos);
      }
    }
    CHECK(refused > 1000);
  }
}

#ifdef NVS_REFERENCE_DIR
TEST_CASE("every reference tensor file reads, names its op and holds tensors", "[safetensors][reference]") {
  int files = 0;
  for (const auto& entry : fs::directory_iterator(NVS_REFERENCE_DIR)) {
    if (entry.path().extension() != ".safetensors") continue;
    ++files;
    INFO(entry.path().filename().string());
    st::File f = st::read(entry.path());
    REQUIRE(f.metadata.count("op"));
    CHECK(!f.metadata.at("op").empty());
    REQUIRE(!f.tensors.empty());
    for (const auto& [name, t] : f.tensors) {
      INFO(name);
      CHECK(!t.data.empty());
      bool finite = true;
      for (float v : t.data) finite = finite && std::isfinite(v);
      CHECK(finite);
      // A gradient has its tensor's shape.
      if (name.rfind("grad_", 0) == 0 && f.tensors.count(name.substr(5))) CHECK(t.shape == f.tensors.at(name.substr(5)).shape);
    }
  }
  CHECK(files >= 30);
}
#endif
