// polychrome — the 3MF writer (see include/polychrome/io/write_3mf.h).
#include "polychrome/io/write_3mf.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>

#include "mesh_writers.h"
#include "polychrome/error.h"
#include "polychrome/io/write_mesh.h"
#include "zip_writer.h"

namespace polychrome {

std::string mmu_segmentation_code(int state) {
  if (state < 1 || state > kMax3mfLabels)
    throw InputError("3MF", "mmu_segmentation", "state " + std::to_string(state) + " outside 1.." + std::to_string(kMax3mfLabels));
  std::vector<bool> bits{false, false};  // number of split sides: 0 (a leaf)
  if (state < 3) {
    bits.push_back(state & 1);
    bits.push_back(state & 2);
  } else {
    bits.push_back(true);
    bits.push_back(true);
    for (int b = 0; b < 4; ++b) bits.push_back(((state - 3) >> b) & 1);
  }
  std::string hex;
  for (size_t i = 0; i < bits.size(); i += 4) {
    int nibble = 0;
    for (int b = 0; b < 4; ++b) nibble |= (bits[i + b] ? 1 : 0) << b;
    hex.push_back("0123456789ABCDEF"[nibble]);
  }
  std::reverse(hex.begin(), hex.end());
  return hex;
}

namespace io_detail {
namespace {

void number(std::string& out, float v) {  // shortest decimal that reads back as this float
  char b[32];
  auto r = std::to_chars(b, b + sizeof b, v);
  out.append(b, r.ptr);
}

std::string hex_color(const Vec3& c) {
  static const char* digits = "0123456789ABCDEF";
  std::string s = "#";
  for (int k = 0; k < 3; ++k) {
    const unsigned char v = to_byte(c[k]);
    s.push_back(digits[v >> 4]);
    s.push_back(digits[v & 15]);
  }
  return s;
}

std::string model_xml(const Mesh& mesh, const FaceRegions& regions, double scale_to_mm) {
  const int K = static_cast<int>(regions.label_colors.size());
  if (K > kMax3mfLabels)
    throw InputError("3MF", "labels", std::to_string(K) + " labels: the slicers' multi-material painting takes at most " +
                                          std::to_string(kMax3mfLabels) + " (one extruder per label)");
  double scale = 1.0;
  if (scale_to_mm > 0) {
    Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    for (const Vec3& p : mesh.positions) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
    const double longest = (hi - lo).maxCoeff();
    if (!(longest > 0)) throw InputError("3MF", "--scale-to", "the mesh has no extent to scale");
    scale = scale_to_mm / longest;
  }
  std::vector<std::string> codes(K);
  for (int k = 0; k < K; ++k) codes[k] = mmu_segmentation_code(k + 1);
  bool any_unlabeled = false;
  for (int l : regions.face_labels) any_unlabeled = any_unlabeled || l < 0;

  std::string x;
  x.reserve(mesh.positions.size() * 60 + mesh.triangles.size() * 90 + 4096);
  x += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
       "<model unit=\"millimeter\" xml:lang=\"en-US\" "
       "xmlns=\"http://schemas.microsoft.com/3dmanufacturing/core/2015/02\" "
       "xmlns:m=\"http://schemas.microsoft.com/3dmanufacturing/material/2015/02\" "
       "xmlns:slic3rpe=\"http://schemas.slic3r.org/3mf/2017/06\">\n"
       " <metadata name=\"Application\">polychrome</metadata>\n"
       " <metadata name=\"slic3rpe:Version3mf\">1</metadata>\n"
       " <metadata name=\"slic3rpe:MmPaintingVersion\">1</metadata>\n"
       " <resources>\n  <m:colorgroup id=\"1\">\n";
  for (int k = 0; k < K; ++k) x += "   <m:color color=\"" + hex_color(regions.label_colors[k]) + "\"/>\n";
  if (any_unlabeled || K == 0) x += "   <m:color color=\"" + hex_color(regions.unlabeled_color) + "\"/>\n";
  const int none_index = K;
  x += "  </m:colorgroup>\n  <object id=\"2\" type=\"model\" pid=\"1\" pindex=\"" +
       std::to_string(K > 0 ? 0 : none_index) + "\">\n   <mesh>\n    <vertices>\n";
  for (const Vec3& p : mesh.positions) {
    x += "     <vertex x=\"";
    number(x, static_cast<float>(p.x() * scale));
    x += "\" y=\"";
    number(x, static_cast<float>(p.y() * scale));
    x += "\" z=\"";
    number(x, static_cast<float>(p.z() * scale));
    x += "\"/>\n";
  }
  x += "    </vertices>\n    <triangles>\n";
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Tri& tri = mesh.triangles[t];
    const int l = regions.face_labels[mesh.triangle_face[t]];
    x += "     <triangle v1=\"" + std::to_string(tri[0]) + "\" v2=\"" + std::to_string(tri[1]) + "\" v3=\"" +
         std::to_string(tri[2]) + "\" pid=\"1\" p1=\"" + std::to_string(l >= 0 ? l : none_index) + "\"";
    if (l >= 0) x += " slic3rpe:mmu_segmentation=\"" + codes[l] + "\" paint_color=\"" + codes[l] + "\"";
    x += "/>\n";
  }
  x += "    </triangles>\n   </mesh>\n  </object>\n </resources>\n <build>\n  <item objectid=\"2\"/>\n </build>\n</model>\n";
  return x;
}

}  // namespace

void write_3mf(std::ostream& os, const Mesh& mesh, const std::vector<Vec3>*, const WriteExtras& extras) {
  if (!extras.regions) throw InputError("3MF", "regions", "a 3MF export needs face labels");
  if (mesh.triangles.empty()) throw InputError("3MF", "mesh", "no triangles");
  const std::string model = model_xml(mesh, *extras.regions, extras.scale_to_mm);
  ZipWriter zip(os);
  zip.add("[Content_Types].xml",
          "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
          "<Types xmlns=\"http://schemas.openxmlformats.org/package/2006/content-types\">\n"
          " <Default Extension=\"rels\" ContentType=\"application/vnd.openxmlformats-package.relationships+xml\"/>\n"
          " <Default Extension=\"model\" ContentType=\"application/vnd.ms-package.3dmanufacturing-3dmodel+xml\"/>\n"
          "</Types>\n");
  zip.add("_rels/.rels",
          "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
          "<Relationships xmlns=\"http://schemas.openxmlformats.org/package/2006/relationships\">\n"
          " <Relationship Target=\"/3D/3dmodel.model\" Id=\"rel0\" "
          "Type=\"http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel\"/>\n"
          "</Relationships>\n");
  zip.add("3D/3dmodel.model", model);
  zip.finish();
}

}  // namespace io_detail
}  // namespace polychrome
