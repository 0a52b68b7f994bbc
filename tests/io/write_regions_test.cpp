// write_mesh_regions: the per-face region outputs (glTF primitives/materials, PLY face colors,
// OBJ materials), the 3MF extruder codes, and that the plain writers are unchanged.
#include <cmath>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "polychrome/error.h"
#include "polychrome/io/read_mesh.h"
#include "polychrome/io/write_3mf.h"
#include "polychrome/io/write_mesh.h"
#include "test_support.h"

using namespace polychrome;

namespace {

/// A 4 × 1 strip (8 triangles) with the left half label 0 (red), the right half label 1 (blue).
struct Strip {
  Mesh m = test::strip(4);
  FaceRegions r;
  Strip() {
    r.label_colors = {Vec3(1, 0, 0), Vec3(0, 0, 1)};
    for (int f = 0; f < m.num_faces(); ++f) {
      const Tri& t = m.triangles[f];
      const double x = (m.positions[t[0]].x() + m.positions[t[1]].x() + m.positions[t[2]].x()) / 3;
      r.face_labels.push_back(x < 2 ? 0 : 1);
    }
  }
};

double srgb_to_linear(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }

}  // namespace

TEST(WriteRegions, MmuSegmentationCodesFollowPrusaSlicersSerialization) {
  // Leaf nibble = (state << 2) for states 1, 2; states ≥ 3: nibble 0b1100 then state − 3,
  // written last nibble first (TriangleSelector::serialize + 3mf.cpp's hex string).
  EXPECT_EQ(mmu_segmentation_code(1), "4");
  EXPECT_EQ(mmu_segmentation_code(2), "8");
  EXPECT_EQ(mmu_segmentation_code(3), "0C");
  EXPECT_EQ(mmu_segmentation_code(4), "1C");
  EXPECT_EQ(mmu_segmentation_code(12), "9C");
  EXPECT_EQ(mmu_segmentation_code(16), "DC");
  EXPECT_THROW(mmu_segmentation_code(0), InputError);
  EXPECT_THROW(mmu_segmentation_code(17), InputError);
}

TEST(WriteRegions, GltfHasOnePrimitiveAndMaterialPerRegion) {
  Strip s;
  const std::string text = write_mesh_regions_to_string("gltf", s.m, nullptr, s.r);
  const nlohmann::json j = nlohmann::json::parse(text);
  const auto& prims = j["meshes"][0]["primitives"];
  ASSERT_EQ(prims.size(), 2u);
  size_t indices = 0;
  for (int k = 0; k < 2; ++k) {
    const auto& mat = j["materials"][prims[k]["material"].get<int>()];
    EXPECT_EQ(mat["name"], "region_" + std::to_string(k));
    const auto& base = mat["pbrMetallicRoughness"]["baseColorFactor"];
    for (int c = 0; c < 3; ++c) EXPECT_DOUBLE_EQ(base[c].get<double>(), srgb_to_linear(s.r.label_colors[k][c]));
    EXPECT_FALSE(prims[k]["attributes"].contains("COLOR_0"));
    indices += j["accessors"][prims[k]["indices"].get<int>()]["count"].get<size_t>();
  }
  EXPECT_EQ(indices, 3u * 8u);
  // Read back by our glTF reader (which gives each primitive its own copy of the vertices):
  // all triangles present once.
  Mesh back = read_mesh_from_memory(write_mesh_regions_to_string("glb", s.m, nullptr, s.r), "regions.glb");
  EXPECT_EQ(back.num_triangles(), 8);
}

TEST(WriteRegions, PlyAndObjCarryTheRegionColors) {
  Strip s;
  const std::string ply = write_mesh_regions_to_string("ply", s.m, nullptr, s.r);
  EXPECT_NE(ply.find("property list uchar int vertex_indices\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n"),
            std::string::npos);
  const size_t body = ply.find("end_header\n") + 11;
  // Faces: the strip's input faces are quads (uchar 4, 4 int32, 3 uchar).
  size_t at = body + 12 * static_cast<size_t>(s.m.num_vertices());
  for (int f = 0; f < s.m.num_faces(); ++f) {
    const int n = static_cast<unsigned char>(ply[at]);
    at += 1 + 4 * n;
    const unsigned char r = ply[at], b = ply[at + 2];
    at += 3;
    EXPECT_EQ(r, s.r.face_labels[f] == 0 ? 255 : 0);
    EXPECT_EQ(b, s.r.face_labels[f] == 1 ? 255 : 0);
  }
  EXPECT_EQ(at, ply.size());
  EXPECT_EQ(read_mesh_from_memory(ply, "r.ply").num_faces(), s.m.num_faces());
  const std::string obj = write_mesh_regions_to_string("obj", s.m, nullptr, s.r);
  EXPECT_NE(obj.find("usemtl region_0\nf "), std::string::npos);
  EXPECT_NE(obj.find("usemtl region_1\nf "), std::string::npos);
  EXPECT_EQ(obj.find("mtllib"), std::string::npos);
  EXPECT_EQ(read_mesh_from_memory(obj, "r.obj").num_faces(), s.m.num_faces());
}

TEST(WriteRegions, PlainWritersAreUnchanged) {
  Strip s;
  for (const char* f : {"ply", "obj", "glb"}) {
    const std::string plain = write_mesh_to_string(f, s.m, nullptr);
    EXPECT_EQ(plain.find("usemtl"), std::string::npos);
    EXPECT_EQ(plain.find("region_"), std::string::npos);
    EXPECT_EQ(plain.find("property uchar red"), std::string::npos);
  }
}

TEST(WriteRegions, RefusesBadLabelsAndTooManyLabelsFor3mf) {
  Strip s;
  FaceRegions bad = s.r;
  bad.face_labels[0] = 2;
  EXPECT_THROW(write_mesh_regions_to_string("ply", s.m, nullptr, bad), InputError);
  bad = s.r;
  bad.face_labels.pop_back();
  EXPECT_THROW(write_mesh_regions_to_string("ply", s.m, nullptr, bad), InputError);
  FaceRegions many = s.r;
  many.label_colors.assign(17, Vec3(0.5, 0.5, 0.5));
  EXPECT_THROW(write_mesh_regions_to_string("3mf", s.m, nullptr, many), InputError);
  many.label_colors.resize(16);
  const std::string zip = write_mesh_regions_to_string("3mf", s.m, nullptr, many);
  EXPECT_EQ(zip.substr(0, 4), std::string("PK\x03\x04", 4));
}
