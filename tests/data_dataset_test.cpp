// Datasets: our store, R2N2's trees and Pix3D's json, each built as a tiny fixture in its real
// layout; layout detection; the stable split; MATLAB Level 5 voxel files written byte by byte
// (plain, compressed, both byte orders); and one-line refusals of broken inputs.
#include <unistd.h>
#include <zlib.h>

#include <bit>
#include <catch2/catch.hpp>

#include "support.hpp"
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

#include "engine/error.hpp"
#include "trainer/data/dataset.hpp"
#include "trainer/data/image.hpp"
#include "trainer/data/mat_file.hpp"
#include "trainer/data/store_format.hpp"
#include "trainer/data/views.hpp"
#include "trainer/data/voxel_files.hpp"
#include "trainer/data/voxels.hpp"

using namespace nvs;
using namespace nvs::data;
namespace fs = std::filesystem;
using json = nlohmann::json;
using Catch::Matchers::Contains;

namespace {

struct TempDir : nvs::test::ScratchDir {
  TempDir() : ScratchDir("dataset-test") {}
};

void write_text(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f << text;
  REQUIRE(f.good());
}

void write_test_png(const fs::path& p, int size) {
  fs::create_directories(p.parent_path());
  Image im = make_image(size, size);
  for (auto& b : im.rgba) b = 200;
  write_png(im, p);
}

void write_test_binvox(const fs::path& p) {
  fs::create_directories(p.parent_path());
  VoxelGrid g = VoxelGrid::empty(4);
  g.occupied[g.index(1, 2, 3)] = 1;
  write_binvox(g, p);
}

// The message of the nvs::Error that f throws; fails the test if it throws nothing.
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    std::string message = e.what();
    CHECK(message.find('\n') == std::string::npos);
    return message;
  }
  FAIL("no nvs::Error thrown");
  return {};
}

// ---- our store ----

json store_views(int views) {
  json list = json::array();
  auto table = view_set(views);
  for (int i = 0; i < views; ++i)
    list.push_back({{"index", i}, {"azimuth", table[size_t(i)].azimuth}, {"elevation", table[size_t(i)].elevation}, {"distance", 1.8}, {"fov", 60.0},
                    {"image", store::view_image_name(i)}});
  return {{"views", list}};
}

void write_store_object(const fs::path& dir, const std::string& category, const std::string& id, int views) {
  fs::path o = dir / category / id;
  write_test_binvox(o / store::kVoxelFile);
  for (int i = 0; i < views; ++i) write_test_png(o / store::view_image_name(i), 8);
  write_text(o / store::kViewsFile, store_views(views).dump());
}

json store_index(int views) {
  return {{"format", store::kFormat}, {"version", store::kVersion}, {"views", views}, {"image_size", 8}, {"seed", 7},
          {"objects", json::array({{{"category", "chair"}, {"id", "a1"}, {"split", "train"}},
                                   {{"category", "car"}, {"id", "b2"}, {"split", "val"}},
                                   {{"category", "table"}, {"id", "c3"}, {"split", "test"}}})}};
}

void write_store(const fs::path& dir, int views) {
  json index = store_index(views);
  for (const auto& o : index["objects"]) write_store_object(dir, o["category"], o["id"], views);
  write_text(dir / store::kIndexFile, index.dump(2));
}

// ---- MATLAB Level 5 files ----

enum : uint32_t { kInt8 = 1, kUint8 = 2, kInt32 = 5, kUint32 = 6, kDouble = 9, kMatrix = 14, kCompressed = 15 };
enum : uint32_t { kDoubleClass = 6, kUint8Class = 9, kLogicalFlag = 0x0200 };

struct MatWriter {
  bool big_endian = false;

  std::string uint(uint64_t v, int bytes) const {
    std::string s(size_t(bytes), '\0');
    for (int i = 0; i < bytes; ++i) s[size_t(big_endian ? bytes - 1 - i : i)] = char((v >> (8 * i)) & 0xff);
    return s;
  }
  std::string header() const {
    std::string text = "MATLAB 5.0 MAT-file, written by the nvs tests";
    text.resize(116, ' ');
    return text + std::string(8, '\0') + uint(0x0100, 2) + (big_endian ? "MI" : "IM");
  }
  // One data element: tag and data padded to 8 bytes, or the small format for up to 4 bytes.
  std::string element(uint32_t type, const std::string& data, bool small_if_possible = true) const {
    if (small_if_possible && data.size() <= 4 && type != kMatrix)
      return uint(uint64_t(data.size()) << 16 | type, 4) + data + std::string(4 - data.size(), '\0');
    std::string padding((8 - data.size() % 8) % 8, '\0');
    return uint(type, 4) + uint(data.size(), 4) + data + (type == kCompressed ? "" : padding);
  }
  // A variable: array flags, dimensions, name, real part (`values` already in `data_type`).
  std::string matrix(const std::string& name, uint32_t array_class, std::vector<int> dims, uint32_t data_type, const std::string& values) const {
    std::string dim_bytes;
    for (int d : dims) dim_bytes += uint(uint32_t(d), 4);
    std::string body = element(kUint32, uint(array_class, 4) + uint(0, 4)) + element(kInt32, dim_bytes) + element(kInt8, name) + element(data_type, values);
    return element(kMatrix, body);
  }
  std::string compressed(const std::string& element_bytes) const {
    uLongf size = compressBound(uLong(element_bytes.size()));
    std::string out(size, '\0');
    REQUIRE(compress2(reinterpret_cast<Bytef*>(out.data()), &size, reinterpret_cast<const Bytef*>(element_bytes.data()), uLong(element_bytes.size()), 6) == Z_OK);
    out.resize(size);
    return element(kCompressed, out, false);
  }
};

// A D^3 test pattern: voxel(i, j, k) set where (i + 2j + 3k) % 5 == 0, listed column-major.
bool pattern(int i, int j, int k) { return (i + 2 * j + 3 * k) % 5 == 0; }

std::string pattern_values(const MatWriter& w, int dim, uint32_t type) {
  std::string values;
  for (int k = 0; k < dim; ++k)
    for (int j = 0; j < dim; ++j)
      for (int i = 0; i < dim; ++i) {
        bool on = pattern(i, j, k);
        if (type == kDouble) values += w.uint(std::bit_cast<uint64_t>(on ? 1.0 : 0.25), 8);  // 0.25: below the 0.5 threshold
        else values += char(on ? 1 : 0);
      }
  return values;
}

// A file with a decoy variable before 'voxel', as MATLAB's save writes variables in order.
std::string mat_file(const MatWriter& w, int dim, uint32_t type, bool compress) {
  std::string decoy = w.matrix("s", kDoubleClass, {1, 1}, kDouble, w.uint(std::bit_cast<uint64_t>(2.5), 8));
  std::string voxel = w.matrix("voxel", type == kDouble ? kDoubleClass : kUint8Class | kLogicalFlag, {dim, dim, dim}, type, pattern_values(w, dim, type));
  return w.header() + (compress ? w.compressed(decoy) + w.compressed(voxel) : decoy + voxel);
}

// Our cell (x, y, z) holds voxel(i, j, k) = (x, D - 1 - z, y) (mat_file.hpp).
size_t pattern_mismatches(const VoxelGrid& g) {
  size_t wrong = 0;
  for (int x = 0; x < g.dim; ++x)
    for (int y = 0; y < g.dim; ++y)
      for (int z = 0; z < g.dim; ++z) wrong += g.at(x, y, z) != pattern(x, g.dim - 1 - z, y);
  return wrong;
}

}  // namespace

TEST_CASE("store: index, views and paths of every object", "[data][dataset]") {
  TempDir t;
  write_store(t.path, 11);
  Dataset d = Dataset::open(t.path);
  CHECK(d.layout() == "nvs");
  CHECK(d.root() == t.path);
  CHECK(d.view_count() == 11);
  CHECK(d.image_size() == 8);
  REQUIRE(d.objects().size() == 3);
  const ObjectEntry& chair = d.objects()[0];
  CHECK(chair.category == "chair");
  CHECK(chair.id == "a1");
  CHECK(chair.split == Split::Train);
  CHECK(chair.voxels == t.path / "chair" / "a1" / "model.binvox");
  CHECK(!chair.mask);
  REQUIRE(chair.images.size() == 11);
  REQUIRE(chair.views.size() == 11);
  for (int i = 0; i < 11; ++i) {
    CHECK(chair.images[size_t(i)] == t.path / "chair" / "a1" / store::view_image_name(i));
    CHECK(chair.views[size_t(i)].view_index == i);
    CHECK(chair.views[size_t(i)].azimuth == view_set(11)[size_t(i)].azimuth);
    CHECK(chair.views[size_t(i)].elevation == view_set(11)[size_t(i)].elevation);
    CHECK(chair.views[size_t(i)].distance == 1.8f);
    CHECK(chair.views[size_t(i)].fov == 60.0f);
  }
  CHECK(store::view_image_name(3) == "03.png");
  for (Split s : {Split::Train, Split::Val, Split::Test}) {
    auto part = d.split(s);
    REQUIRE(part.size() == 1);
    CHECK(part[0]->split == s);
  }
  CHECK(d.split(Split::Val)[0]->id == "b2");
  CHECK(read_voxels(chair.voxels).at(1, 2, 3));

  // The index file itself also opens its store; 24 views read the same way.
  TempDir t24;
  write_store(t24.path, 24);
  Dataset d24 = Dataset::open(t24.path / "index.json");
  CHECK(d24.layout() == "nvs");
  CHECK(d24.view_count() == 24);
  CHECK(d24.objects()[2].views[23].elevation == -90.0f);
}

TEST_CASE("store: broken indexes and objects are refused, naming the file", "[data][dataset]") {
  TempDir t;
  write_store(t.path, 11);
  const std::string index_file = (t.path / "index.json").string();
  json index = store_index(11);
  auto rewrite = [&](const json& j) { write_text(t.path / "index.json", j.dump()); };
  auto open_error = [&] { return error_of([&] { Dataset::open_store(t.path); }); };

  SECTION("an id that leaves the directory") {
    index["objects"][1]["id"] = "../etc";
    rewrite(index);
    CHECK(open_error() == index_file + ": object 1: id '../etc' is not a plain name");
  }
  SECTION("a category with a separator, an absolute id, an empty one") {
    index["objects"][0]["category"] = "chair/a1";
    rewrite(index);
    CHECK_THAT(open_error(), Contains("object 0: category 'chair/a1' is not a plain name"));
    index["objects"][0]["category"] = "chair";
    index["objects"][2]["id"] = "/tmp";
    rewrite(index);
    CHECK_THAT(open_error(), Contains("object 2: id '/tmp' is not a plain name"));
    index["objects"][2]["id"] = "";
    rewrite(index);
    CHECK_THAT(open_error(), Contains("object 2: id '' is not a plain name"));
  }
  SECTION("the wrong format, version or view count") {
    index["format"] = "something-else";
    rewrite(index);
    CHECK(open_error() == index_file + ": format 'something-else', expected 'nvs-dataset'");
    index = store_index(11);
    index["version"] = 2;
    rewrite(index);
    CHECK_THAT(open_error(), Contains("version 2"));
    index = store_index(11);
    index["views"] = 12;
    rewrite(index);
    CHECK_THAT(open_error(), Contains("views 12, 11 or 24 expected"));
    index = store_index(11);
    index.erase("image_size");
    rewrite(index);
    CHECK(open_error() == index_file + ": 'image_size' missing or not an integer");
  }
  SECTION("malformed JSON") {
    write_text(t.path / "index.json", "{\"format\": \"nvs-dataset\",\n \"version\": 1,,\n}");
    std::string e = open_error();
    CHECK_THAT(e, Contains(index_file + ": not valid JSON: parse error at line 2"));
    CHECK_THAT(e, !Contains("json.exception"));
  }
  SECTION("an unknown split, a duplicate") {
    index["objects"][1]["split"] = "training";
    rewrite(index);
    CHECK_THAT(open_error(), Contains("object 1: unknown split 'training'"));
    index = store_index(11);
    index["objects"][2] = index["objects"][0];
    rewrite(index);
    CHECK_THAT(open_error(), Contains("object 2: chair/a1 is listed already as object 0"));
  }
  SECTION("objects listed but not on disk") {
    index["objects"].push_back({{"category", "lamp"}, {"id", "zz"}, {"split", "train"}});
    index["objects"].push_back({{"category", "sofa"}, {"id", "yy"}, {"split", "test"}});
    rewrite(index);
    CHECK(open_error() == index_file + ": 2 listed object(s) missing on disk (a half-made or moved dataset): lamp/zz, sofa/yy");
  }
  SECTION("a missing views.json, image or voxel file") {
    fs::remove(t.path / "car" / "b2" / "views.json");
    CHECK(open_error() == (t.path / "car" / "b2" / "views.json").string() + ": no such file");
    write_store_object(t.path, "car", "b2", 11);
    fs::remove(t.path / "car" / "b2" / "07.png");
    CHECK_THAT(open_error(), Contains("views.json: view 7: image " + (t.path / "car" / "b2" / "07.png").string() + " missing"));
    write_store_object(t.path, "car", "b2", 11);
    fs::remove(t.path / "car" / "b2" / "model.binvox");
    CHECK_THAT(open_error(), Contains("object 1: " + (t.path / "car" / "b2" / "model.binvox").string() + " missing"));
  }
  SECTION("views.json out of order, of the wrong view set, or naming a path") {
    fs::path views_file = t.path / "table" / "c3" / "views.json";
    json views = store_views(11);
    std::swap(views["views"][2], views["views"][3]);
    write_text(views_file, views.dump());
    CHECK_THAT(open_error(), Contains("views.json: view 2: index 3, expected 2"));
    write_text(views_file, store_views(24).dump());
    CHECK_THAT(open_error(), Contains("views.json: 24 views, the dataset has 11"));
    views = store_views(11);
    views["views"][5]["azimuth"] = 10.0;
    write_text(views_file, views.dump());
    CHECK_THAT(open_error(), Contains("views.json: view 5: azimuth 10.000000"));
    views = store_views(11);
    views["views"][0]["image"] = "../../chair/a1/00.png";
    write_text(views_file, views.dump());
    CHECK_THAT(open_error(), Contains("views.json: view 0: image '../../chair/a1/00.png' is not a plain file name"));
  }
}

TEST_CASE("r2n2: objects in both trees, in renderings.txt order, unknown synsets skipped", "[data][dataset]") {
  TempDir t;
  fs::path render = t.path / "ShapeNetRendering", vox = t.path / "ShapeNetVox32";
  auto write_object = [&](const std::string& synset, const std::string& id, bool with_list) {
    fs::path r = render / synset / id / "rendering";
    for (int i = 0; i < 3; ++i) write_test_png(r / store::view_image_name(i), 6);
    if (with_list) write_text(r / "renderings.txt", "02.png\n00.png\n01.png\n");
    write_text(r / "rendering_metadata.txt", "10.5 25.0 0 0.8 25\n200 30.5 0 0.9 25\n300.25 20 0 0.7 25\n");
  };
  write_object("03001627", "chair1", true);
  write_test_binvox(vox / "03001627" / "chair1" / "model.binvox");
  write_object("03001627", "chair2_novox", true);  // no voxels: skipped
  write_object("02958343", "car1", false);
  write_test_binvox(vox / "02958343" / "car1" / "model.binvox");
  write_object("99999999", "other", true);  // not one of the 13 synsets: skipped
  write_test_binvox(vox / "99999999" / "other" / "model.binvox");

  Dataset d = Dataset::open(t.path);
  CHECK(d.layout() == "r2n2");
  CHECK(d.view_count() == 3);
  CHECK(d.image_size() == 6);
  REQUIRE(d.objects().size() == 2);
  const ObjectEntry& car = d.objects()[0];  // synset folders in order: 02958343 first
  const ObjectEntry& chair = d.objects()[1];
  CHECK(car.category == "car");
  CHECK(car.id == "car1");
  CHECK(chair.category == "chair");
  CHECK(chair.voxels == vox / "03001627" / "chair1" / "model.binvox");
  CHECK(chair.split == split_for("chair", "chair1"));
  REQUIRE(chair.images.size() == 3);
  CHECK(chair.images[0].filename() == "02.png");
  CHECK(chair.images[1].filename() == "00.png");
  CHECK(car.images[0].filename() == "00.png");
  CHECK(car.images[2].filename() == "02.png");
  const ViewInfo& v = chair.views[2];
  CHECK(v.azimuth == 300.25f);
  CHECK(v.elevation == 20.0f);
  CHECK(v.distance == 0.7f);
  CHECK(v.fov == 25.0f);
  CHECK(v.view_index == -1);

  fs::path metadata = render / "03001627" / "chair1" / "rendering" / "rendering_metadata.txt";
  write_text(metadata, "10.5 25.0 0 0.8 25\n200 30.5 0 0.9\n300.25 20 0 0.7 25\n");
  CHECK(error_of([&] { Dataset::open(t.path); }) == metadata.string() + ": line 2: 5 finite numbers expected (azimuth elevation in-plane distance-ratio fov)");
  write_text(metadata, "10.5 25.0 0 0.8 25\n\n200 30.5 0 0.9 nan\n300.25 20 0 0.7 25\n");  // the file's line numbers
  CHECK_THAT(error_of([&] { Dataset::open(t.path); }), Contains("rendering_metadata.txt: line 3: 5 finite numbers expected"));
  fs::path list = render / "03001627" / "chair1" / "rendering" / "renderings.txt";
  write_text(list, "02.png\n\n0\x1b[2J.png\n01.png\n");  // a control character is no plain name
  write_text(metadata, "10.5 25.0 0 0.8 25\n200 30.5 0 0.9 25\n300.25 20 0 0.7 25\n");
  CHECK(error_of([&] { Dataset::open(t.path); }) == list.string() + ": line 3: '0\\x1b[2J.png' is not a plain file name");
  write_text(list, "02.png\n03.png\n01.png\n");
  CHECK(error_of([&] { Dataset::open(t.path); }) == list.string() + ": line 2: '" + (list.parent_path() / "03.png").string() + "' missing");
  write_text(list, "02.png\n00.png\n01.png\n");
  write_text(metadata, "10.5 25.0 0 0.8 25\n");
  CHECK_THAT(error_of([&] { Dataset::open(t.path); }), Contains("rendering_metadata.txt: 1 views for 3 images"));
  fs::remove_all(vox / "03001627");
  fs::remove_all(vox / "02958343");
  CHECK_THAT(error_of([&] { Dataset::open_r2n2(render, vox); }), Contains("no object of the 13 ShapeNet categories"));
}

TEST_CASE("pix3d: one test object per record, its view from cam_position", "[data][dataset]") {
  TempDir t;
  MatWriter w;
  write_text(t.path / "model/chair/IKEA_X/voxel.mat", mat_file(w, 4, kUint8, false));
  write_text(t.path / "model/sofa/IKEA_Y/voxel.mat", mat_file(w, 4, kUint8, false));
  for (const char* name : {"img/chair/0001.png", "mask/chair/0001.png", "img/sofa/0007.png", "mask/sofa/0007.png"}) write_test_png(t.path / name, 5);
  glm::vec3 near_view4 = camera_position(View{92, 28}, 2.5f);  // view 4 is (90, 30)
  json records = json::array({
      {{"img", "img/chair/0001.png"}, {"mask", "mask/chair/0001.png"}, {"voxel", "model/chair/IKEA_X/voxel.mat"}, {"category", "chair"},
       {"cam_position", {near_view4.x, near_view4.y, near_view4.z}}, {"focal_length", 35.0}, {"img_size", {5, 5}}, {"truncated", false}},
      {{"img", "img/sofa/0007.png"}, {"mask", "mask/sofa/0007.png"}, {"voxel", "model/sofa/IKEA_Y/voxel.mat"}, {"category", "sofa"},
       {"cam_position", {-1.0, 1.4142135, 1.0}}},  // azimuth 315, elevation 45: nearest view 10 (315, 60)
  });
  write_text(t.path / "pix3d.json", records.dump());

  Dataset d = Dataset::open(t.path);
  CHECK(d.layout() == "pix3d");
  CHECK(d.view_count() == 1);
  CHECK(d.image_size() == 0);
  REQUIRE(d.objects().size() == 2);
  const ObjectEntry& chair = d.objects()[0];
  CHECK(chair.category == "chair");
  CHECK(chair.id == "0001");
  CHECK(chair.split == Split::Test);
  REQUIRE(chair.images.size() == 1);
  CHECK(chair.images[0] == t.path / "img/chair/0001.png");
  REQUIRE(chair.mask);
  CHECK(*chair.mask == t.path / "mask/chair/0001.png");
  CHECK(chair.voxels == t.path / "model/chair/IKEA_X/voxel.mat");
  REQUIRE(chair.views.size() == 1);
  CHECK(chair.views[0].azimuth == Approx(92.0f).margin(1e-3));
  CHECK(chair.views[0].elevation == Approx(28.0f).margin(1e-3));
  CHECK(chair.views[0].distance == Approx(2.5f).margin(1e-5));
  CHECK(chair.views[0].fov == Approx(2 * std::atan(16.0 / 35.0) * 180 / 3.14159265358979).margin(1e-4));
  CHECK(chair.views[0].view_index == 4);
  const ViewInfo& sofa = d.objects()[1].views[0];
  CHECK(sofa.azimuth == Approx(315.0f).margin(1e-3));
  CHECK(sofa.elevation == Approx(45.0f).margin(1e-3));
  CHECK(sofa.distance == Approx(2.0f).margin(1e-5));
  CHECK(sofa.fov == 0.0f);
  CHECK(sofa.view_index == 10);
  CHECK(pattern_mismatches(read_voxels(chair.voxels)) == 0);
  CHECK(Dataset::open(t.path / "pix3d.json").objects().size() == 2);

  const std::string file = (t.path / "pix3d.json").string();
  auto error_with = [&](size_t record, const char* key, const json& value) {
    json broken = records;
    if (value.is_null()) broken[record].erase(key);
    else broken[record][key] = value;
    write_text(t.path / "pix3d.json", broken.dump());
    return error_of([&] { Dataset::open_pix3d(t.path / "pix3d.json"); });
  };
  CHECK(error_with(1, "img", "/etc/passwd") == file + ": record 1: 'img' path '/etc/passwd' is absolute");
  CHECK(error_with(0, "voxel", "model/../../x/voxel.mat") == file + ": record 0: 'voxel' path 'model/../../x/voxel.mat' goes up with '..'");
  CHECK(error_with(1, "cam_position", nullptr) == file + ": record 1: 'cam_position' missing or not 3 numbers");
  CHECK(error_with(0, "cam_position", {1.0, 2.0}) == file + ": record 0: 'cam_position' missing or not 3 numbers");
  CHECK(error_with(0, "cam_position", {1.0, "2", 3.0}) == file + ": record 0: 'cam_position' missing or not 3 numbers");
  CHECK(error_with(0, "category", 3) == file + ": record 0: 'category' missing or not a string");
  CHECK_THAT(error_with(1, "mask", "mask/sofa/0008.png"), Contains("record 1: 'mask' file '" + (t.path / "mask/sofa/0008.png").string() + "' missing"));
  write_text(t.path / "pix3d.json", "[{\"img\": \"img/chair/0001.png\",]");
  CHECK_THAT(error_of([&] { Dataset::open(t.path); }), Contains(file + ": not valid JSON: parse error at line 1"));
  write_text(t.path / "pix3d.json", "{\"img\": \"img/chair/0001.png\"}");
  CHECK(error_of([&] { Dataset::open(t.path); }) == file + ": not a JSON array of records");
}

TEST_CASE("open: detects the layout or says what it looked for", "[data][dataset]") {
  TempDir t;
  CHECK(error_of([&] { Dataset::open(t.path); }) ==
        t.path.string() + ": not a dataset: looked for index.json (our store), ShapeNetRendering/ with ShapeNetVox32/ (R2N2) and pix3d.json (Pix3D)");
  fs::create_directories(t.path / "ShapeNetRendering");  // half an R2N2 tree is not one
  CHECK_THAT(error_of([&] { Dataset::open(t.path); }), Contains("not a dataset"));
  CHECK(error_of([&] { Dataset::open(t.path / "nowhere"); }) == (t.path / "nowhere").string() + ": no such file or directory");
  write_text(t.path / "notes.txt", "x");
  CHECK_THAT(error_of([&] { Dataset::open(t.path / "notes.txt"); }), Contains("notes.txt: not a dataset"));
}

TEST_CASE("split_for: stable, about 70/10/20, by category and id", "[data][dataset]") {
  int counts[3] = {0, 0, 0};
  int differ_by_category = 0;
  const int n = 10000;
  for (int i = 0; i < n; ++i) {
    std::string id = "obj" + std::to_string(i);
    Split s = split_for("chair", id);
    CHECK(split_for("chair", id) == s);
    counts[int(s)]++;
    differ_by_category += split_for("lamp", id) != s;
  }
  double train = double(counts[0]) / n, val = double(counts[1]) / n, test = double(counts[2]) / n;
  std::printf("split_for over %d ids: train %.4f val %.4f test %.4f; %d ids split differently as 'lamp'\n", n, train, val, test, differ_by_category);
  CHECK(std::fabs(train - 0.7) < 0.02);
  CHECK(std::fabs(val - 0.1) < 0.02);
  CHECK(std::fabs(test - 0.2) < 0.02);
  CHECK(differ_by_category > n / 4);
  for (int i = 0; i < 100; ++i) CHECK(split_for("car", std::to_string(i), 0.5, 0.5) != Split::Test);
  CHECK_THROWS_AS(split_for("car", "x", 0.8, 0.3), Error);
  CHECK(parse_split(split_name(Split::Val)) == Split::Val);
  CHECK_THROWS_AS(parse_split("Train"), Error);
}

TEST_CASE("synsets: the 13 R2N2 categories both ways", "[data][dataset]") {
  const char* synsets[] = {"02691156", "02828884", "02933112", "02958343", "03001627", "03211117", "03636649",
                           "03691459", "04090263", "04256520", "04379243", "04401088", "04530566"};
  for (const char* s : synsets) {
    auto category = category_for_synset(s);
    REQUIRE(category);
    CHECK(synset_for_category(*category) == std::string_view(s));
  }
  CHECK(category_for_synset("03001627") == std::string_view("chair"));
  CHECK(category_for_synset("04530566") == std::string_view("watercraft"));
  CHECK(!category_for_synset("02747177"));  // ShapeNet's trash bin: not one of R2N2's
  CHECK(!synset_for_category("bed"));
}

TEST_CASE("mat: Level 5 voxel arrays, plain and compressed, either byte order", "[data][dataset]") {
  TempDir t;
  fs::path p = t.path / "voxel.mat";
  for (bool big_endian : {false, true})
    for (bool compress : {false, true})
      for (uint32_t type : {kUint8, kDouble}) {
        MatWriter w{big_endian};
        write_text(p, mat_file(w, 5, type, compress));
        VoxelGrid g = read_mat_voxels(p);
        CAPTURE(big_endian, compress, type);
        REQUIRE(g.dim == 5);
        CHECK(g.count() == 25);  // (i + 2j + 3k) % 5 == 0: one cell in five
        CHECK(pattern_mismatches(g) == 0);
        CHECK(g.translate == glm::vec3(-0.5f));
        CHECK(g.scale == 1.0f);
      }
  // Matching Mesh R-CNN's np.rot90(voxel, 3, axes=(1, 2)): voxel(0, 0, 1) (j = 0, k = 1) is
  // cell (0, 1, D - 1).
  MatWriter w;
  std::string one(27, '\0');
  one[size_t(0 + 3 * (0 + 3 * 1))] = 1;
  write_text(p, w.header() + w.matrix("voxel", kUint8Class, {3, 3, 3}, kUint8, one));
  VoxelGrid g = read_mat_voxels(p);
  CHECK(g.count() == 1);
  CHECK(g.at(0, 1, 2));
}

TEST_CASE("mat: truncated, corrupt and unexpected files are refused, naming the file", "[data][dataset]") {
  TempDir t;
  fs::path p = t.path / "voxel.mat";
  const std::string name = p.string();
  MatWriter w;
  for (bool compress : {false, true}) {
    std::string whole = mat_file(w, 3, kUint8, compress);
    size_t refused = 0;
    for (size_t size = 0; size < whole.size(); ++size) {
      write_text(p, whole.substr(0, size));
      std::string e = error_of([&] { read_mat_voxels(p); });
      refused += e.rfind(name + ": ", 0) == 0;
    }
    std::printf("mat (%s, %zu bytes): every shorter prefix refused naming the file: %zu of %zu\n", compress ? "compressed" : "plain", whole.size(),
                refused, whole.size());
    CHECK(refused == whole.size());
  }
  std::string compressed = mat_file(w, 4, kUint8, true);
  compressed[compressed.size() - 20] ^= 0x5a;  // inside the second element's zlib stream
  write_text(p, compressed);
  CHECK_THAT(error_of([&] { read_mat_voxels(p); }), Contains(name + ": ") && Contains("compressed element at byte"));

  auto refusal = [&](const std::string& bytes) {
    write_text(p, bytes);
    return error_of([&] { read_mat_voxels(p); });
  };
  // Random corruption: every result is a grid or an nvs::Error, never a crash or a hang.
  std::mt19937 rng(5);
  for (bool compress : {false, true}) {
    const std::string whole = mat_file(w, 4, kUint8, compress);
    int refused = 0, read = 0;
    for (int trial = 0; trial < 300; ++trial) {
      std::string bytes = whole;
      for (int flips = 1 + int(rng() % 3); flips > 0; --flips) bytes[128 + rng() % (bytes.size() - 128)] = char(rng());
      write_text(p, bytes);
      try {
        read += read_mat_voxels(p).dim == 4;
      } catch (const Error& e) {
        refused += std::string(e.what()).rfind(name + ": ", 0) == 0;
      }
    }
    std::printf("mat (%s): 300 randomly corrupted files: %d refused naming the file, %d still read as 4^3\n", compress ? "compressed" : "plain", refused, read);
    CHECK(refused + read == 300);
    CHECK(refused > 0);
  }
  // A compressed element whose tag claims far more than its stream can hold.
  std::string tag = w.uint(kMatrix, 4) + w.uint(1u << 30, 4);
  CHECK_THAT(refusal(w.header() + w.compressed(tag)), Contains("more than deflate expands to"));

  std::string values(8, '\1');
  CHECK(refusal(w.header() + w.matrix("v", kUint8Class, {2, 2, 2}, kUint8, values)) == name + ": no variable named 'voxel' (variables: 'v')");
  CHECK(refusal(w.header()) == name + ": no variable named 'voxel' (no variables)");
  CHECK(refusal(w.header() + w.matrix("voxel", kUint8Class, {2, 2, 1, 2}, kUint8, values)) ==
        name + ": 'voxel' is 2x2x1x2, a cubic 3-D array of at most 1024^3 expected");
  CHECK(refusal(w.header() + w.matrix("voxel", kUint8Class, {4, 4, 2}, kUint8, std::string(32, '\1'))) ==
        name + ": 'voxel' is 4x4x2, a cubic 3-D array of at most 1024^3 expected");
  // A header claiming 1000^3 cells over 8 bytes of data: refused before any allocation.
  CHECK(refusal(w.header() + w.matrix("voxel", kUint8Class, {1000, 1000, 1000}, kUint8, values)) ==
        name + ": 'voxel' is 1000x1000x1000 but its data hold 8 values");
  CHECK(refusal(w.header() + w.matrix("voxel", 1, {2, 2, 2}, kUint8, values)) == name + ": 'voxel' is not a numeric or logical array (class 1)");
  std::string v73 = w.header();
  v73[124] = 0, v73[125] = 2;
  CHECK(refusal(v73) == name + ": a MATLAB 7.3 MAT file (HDF5), not supported: save it with -v7");
  std::string v4 = w.header();
  v4[126] = v4[127] = 0;
  CHECK_THAT(refusal(v4), Contains("not a MATLAB Level 5 MAT file"));
  CHECK_THAT(refusal(w.header() + w.element(kMatrix, std::string(16, '\xff'))), Contains("truncated") || Contains("corrupt"));
  CHECK(error_of([&] { read_voxels(t.path / "voxel.npy"); }) == (t.path / "voxel.npy").string() + ": unknown voxel file type '.npy' (.binvox or .mat expected)");
}
