#include "server/scene/loader.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <chrono>
#include <cstring>
#include <opencv2/imgcodecs.hpp>

#include "common/error.h"
#include "common/text.h"
#include "tests/server/scene/test_files.h"

namespace ans::scene {
namespace {

using ans::base64;
using testing::make_temp_dir;
using testing::write_file;

// A 4x2 PNG: top-left pixel pure red, everything else blue (RGB as stored in Texture).
std::string write_png(const std::filesystem::path& p) {
  cv::Mat img(2, 4, CV_8UC3, cv::Scalar(255, 0, 0));  // BGR: blue
  img.at<cv::Vec3b>(0, 0) = cv::Vec3b(0, 0, 255);     // BGR: red
  cv::imwrite(p.string(), img);
  std::vector<uint8_t> buf;
  cv::imencode(".png", img, buf);
  return std::string(buf.begin(), buf.end());
}

const char* kQuadObj =
    "mtllib quad.mtl\n"
    "v 0 0 0\nv 2 0 0\nv 2 3 0\nv 0 3 0\n"
    "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
    "usemtl floor_wood\n"
    "f 1/1 2/2 3/3 4/4\n";

TEST(LoadMesh, ObjWithMtlAndPngTexture) {
  const auto dir = make_temp_dir();
  write_png(dir / "wood.png");
  write_file(dir / "quad.obj", kQuadObj);
  write_file(dir / "quad.mtl", "newmtl floor_wood\nKd 0.5 0.25 0.125\nmap_Kd wood.png\n");
  const Mesh m = load_mesh(dir / "quad.obj", {.up_axis = UpAxis::Z});
  ASSERT_EQ(m.triangle_count(), 2u);
  EXPECT_EQ(m.positions.size(), 4u);
  EXPECT_EQ(m.uvs.size(), m.positions.size());
  EXPECT_TRUE(m.colors.empty());
  ASSERT_EQ(m.triangle_material.size(), 2u);
  const Material& mat = m.materials.at(m.triangle_material[0]);
  EXPECT_EQ(mat.name, "floor_wood");
  EXPECT_TRUE(mat.base_color.isApprox(Eigen::Vector3f(0.5f, 0.25f, 0.125f)));
  ASSERT_GE(mat.texture, 0);
  const Texture& tex = m.textures.at(mat.texture);
  EXPECT_EQ(tex.width, 4);
  EXPECT_EQ(tex.height, 2);
  ASSERT_EQ(tex.rgb.size(), 24u);
  EXPECT_EQ(tex.rgb[0], 255);  // top-left red, in RGB order
  EXPECT_EQ(tex.rgb[1], 0);
  EXPECT_EQ(tex.rgb[2], 0);
  EXPECT_EQ(tex.rgb[3 * 5 + 2], 255);  // second row blue
  EXPECT_TRUE(m.bounds_min().isApprox(Eigen::Vector3f(0, 0, 0)));
  EXPECT_TRUE(m.bounds_max().isApprox(Eigen::Vector3f(2, 3, 0)));
}

TEST(LoadMesh, YUpMapsToWorldZUpRightHanded) {
  const auto dir = make_temp_dir();
  write_file(dir / "tri.obj", "v 1 2 3\nv 2 2 3\nv 1 2 4\nf 1 2 3\n");
  const Mesh m = load_mesh(dir / "tri.obj", {.up_axis = UpAxis::Y});
  ASSERT_EQ(m.triangle_count(), 1u);
  // (x, y, z) -> (x, -z, y)
  EXPECT_TRUE(m.positions[m.indices[0]].isApprox(Eigen::Vector3f(1, -3, 2)));
  EXPECT_TRUE(m.positions[m.indices[1]].isApprox(Eigen::Vector3f(2, -3, 2)));
  EXPECT_TRUE(m.positions[m.indices[2]].isApprox(Eigen::Vector3f(1, -4, 2)));
  // The file's triangle faces -y (down there); in the world it must face -z: a rotation, not a reflection.
  const Eigen::Vector3f n = (m.positions[m.indices[1]] - m.positions[m.indices[0]])
                                .cross(m.positions[m.indices[2]] - m.positions[m.indices[0]]);
  EXPECT_NEAR(n.normalized().z(), -1.0f, 1e-6f);  // file normal (1,0,0)x(0,0,1) = (0,-1,0)
  EXPECT_TRUE(y_up_to_world(world_to_y_up(Eigen::Vector3d(1, 2, 3))).isApprox(Eigen::Vector3d(1, 2, 3)));
}

TEST(LoadMesh, UnitScale) {
  const auto dir = make_temp_dir();
  write_file(dir / "tri.obj", "v 0 0 0\nv 100 0 0\nv 0 200 0\nf 1 2 3\n");
  const Mesh m = load_mesh(dir / "tri.obj", {.up_axis = UpAxis::Z, .unit_scale = 0.01});
  EXPECT_TRUE(m.bounds_max().isApprox(Eigen::Vector3f(1, 2, 0)));
  EXPECT_THROW(load_mesh(dir / "tri.obj", {.unit_scale = 0.0}), Error);
}

TEST(LoadMesh, PlyVertexColours) {
  const auto dir = make_temp_dir();
  write_file(dir / "c.ply",
             "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
             "property uchar red\nproperty uchar green\nproperty uchar blue\nelement face 1\n"
             "property list uchar int vertex_indices\nend_header\n"
             "0 0 0 255 0 0\n1 0 0 0 255 0\n0 1 0 0 0 255\n3 0 1 2\n");
  const Mesh m = load_mesh(dir / "c.ply", {.up_axis = UpAxis::Z});
  ASSERT_EQ(m.triangle_count(), 1u);
  ASSERT_EQ(m.colors.size(), 3u);
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3f& p = m.positions[m.indices[k]];
    const Eigen::Vector3f& c = m.colors[m.indices[k]];
    const Eigen::Vector3f want = p.x() > 0.5f ? Eigen::Vector3f(0, 1, 0)
                                 : p.y() > 0.5f ? Eigen::Vector3f(0, 0, 1)
                                                : Eigen::Vector3f(1, 0, 0);
    EXPECT_TRUE(c.isApprox(want, 1e-3f)) << c.transpose();
  }
}

// A glTF with one triangle, a named material with a base colour factor and an embedded (data URI) PNG texture.
std::string make_gltf(const std::string& png) {
  std::string bin;
  const float pos[9] = {0, 0, 0, 1, 0, 0, 0, 0, -1};  // y-up floor triangle, facing +y
  const float uv[6] = {0, 0, 1, 0, 0, 1};
  const uint16_t idx[4] = {0, 1, 2, 0};  // padded to 4 bytes
  bin.append(reinterpret_cast<const char*>(pos), sizeof(pos));
  bin.append(reinterpret_cast<const char*>(uv), sizeof(uv));
  bin.append(reinterpret_cast<const char*>(idx), sizeof(idx));
  return R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],
 "meshes":[{"primitives":[{"attributes":{"POSITION":0,"TEXCOORD_0":1},"indices":2,"material":0}]}],
 "materials":[{"name":"floor_tile","pbrMetallicRoughness":{"baseColorFactor":[0.2,0.4,0.6,1.0],
   "baseColorTexture":{"index":0}}}],
 "textures":[{"source":0}],
 "images":[{"uri":"data:image/png;base64,)" + base64(png) + R"("}],
 "buffers":[{"byteLength":68,"uri":"data:application/octet-stream;base64,)" + base64(bin) + R"("}],
 "bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":24},
   {"buffer":0,"byteOffset":60,"byteLength":6}],
 "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,-1],"max":[1,0,0]},
   {"bufferView":1,"componentType":5126,"count":3,"type":"VEC2"},
   {"bufferView":2,"componentType":5123,"count":3,"type":"SCALAR"}]})";
}

TEST(LoadMesh, GltfBaseColourAndEmbeddedTexture) {
  const auto dir = make_temp_dir();
  const std::string png = write_png(dir / "unused.png");
  write_file(dir / "tri.gltf", make_gltf(png));
  const Mesh m = load_mesh(dir / "tri.gltf");  // y-up by default
  ASSERT_EQ(m.triangle_count(), 1u);
  const Material& mat = m.materials.at(m.triangle_material[0]);
  EXPECT_EQ(mat.name, "floor_tile");
  EXPECT_TRUE(mat.base_color.isApprox(Eigen::Vector3f(0.2f, 0.4f, 0.6f)));
  ASSERT_GE(mat.texture, 0);
  EXPECT_EQ(m.textures.at(mat.texture).width, 4);
  EXPECT_EQ(m.textures.at(mat.texture).rgb[0], 255);
  ASSERT_EQ(m.uvs.size(), 3u);
  // glTF's UV origin is the image's top-left; assimp (and Mesh) use the bottom-left: v' = 1 - v.
  int origin_vertices = 0;
  for (size_t i = 0; i < 3; ++i) {
    if (!m.positions[i].isZero()) continue;
    ++origin_vertices;
    EXPECT_TRUE(m.uvs[i].isApprox(Eigen::Vector2f(0, 1))) << m.uvs[i].transpose();
  }
  EXPECT_EQ(origin_vertices, 1);
  // The file's (0, 0, -1) is world (0, 1, 0); the floor faces world +z.
  EXPECT_TRUE(m.bounds_max().isApprox(Eigen::Vector3f(1, 1, 0)));
  const Eigen::Vector3f n = (m.positions[m.indices[1]] - m.positions[m.indices[0]])
                                .cross(m.positions[m.indices[2]] - m.positions[m.indices[0]]);
  EXPECT_GT(n.normalized().z(), 0.99f);
}

// glTF's KHR_texture_transform (a tiled floor: the texture scaled, offset or rotated on the UVs) is baked into the
// UVs, as a glTF viewer draws it.
TEST(LoadMesh, GltfTextureTransformIsAppliedToTheUvs) {
  const auto dir = make_temp_dir();
  const std::string png = write_png(dir / "unused.png");
  std::string gltf = make_gltf(png);
  const std::string plain = R"("baseColorTexture":{"index":0})";
  const auto at = gltf.find(plain);
  ASSERT_NE(at, std::string::npos);
  gltf.replace(at, plain.size(),
               R"("baseColorTexture":{"index":0,"extensions":{"KHR_texture_transform":{"scale":[2,3],)"
               R"("offset":[0.5,0.25]}}})");
  gltf.replace(gltf.find(R"({"asset")"), 1, R"({"extensionsUsed":["KHR_texture_transform"],)");
  write_file(dir / "plain.gltf", make_gltf(png));
  write_file(dir / "tiled.gltf", gltf);
  const Mesh a = load_mesh(dir / "plain.gltf"), b = load_mesh(dir / "tiled.gltf");
  ASSERT_EQ(a.uvs.size(), 3u);
  ASSERT_EQ(b.uvs.size(), 3u);
  // In glTF's convention (origin top-left) uv' = uv * scale + offset; Mesh keeps assimp's v (bottom-left): v = 1 - v_gltf.
  for (std::size_t i = 0; i < 3; ++i) {
    const Eigen::Vector2f g(a.uvs[i].x(), 1.0f - a.uvs[i].y());  // the file's own UV
    const Eigen::Vector2f want(g.x() * 2.0f + 0.5f, 1.0f - (g.y() * 3.0f + 0.25f));
    EXPECT_TRUE(b.uvs[i].isApprox(want, 1e-5f)) << i << ": " << b.uvs[i].transpose() << " vs " << want.transpose();
  }
  // A quarter turn (glTF: uv' = R uv, R = [cos -sin; sin cos]) with an offset.
  std::string turned = make_gltf(png);
  turned.replace(turned.find(plain), plain.size(),
                 R"("baseColorTexture":{"index":0,"extensions":{"KHR_texture_transform":{"rotation":1.5707963267948966,)"
                 R"("offset":[1,0]}}})");
  turned.replace(turned.find(R"({"asset")"), 1, R"({"extensionsUsed":["KHR_texture_transform"],)");
  write_file(dir / "turned.gltf", turned);
  const Mesh c = load_mesh(dir / "turned.gltf");
  ASSERT_EQ(c.uvs.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    const Eigen::Vector2f g(a.uvs[i].x(), 1.0f - a.uvs[i].y());
    const Eigen::Vector2f want(1.0f - g.y(), 1.0f - g.x());
    EXPECT_LT((c.uvs[i] - want).norm(), 1e-5f) << i << ": " << c.uvs[i].transpose() << " vs " << want.transpose();
  }
}

TEST(LoadMesh, MissingTextureWarnsAndKeepsBaseColour) {
  const auto dir = make_temp_dir();
  write_file(dir / "quad.obj", kQuadObj);
  write_file(dir / "quad.mtl", "newmtl floor_wood\nKd 0.5 0.25 0.125\nmap_Kd missing_wood.png\n");
  ::testing::internal::CaptureStderr();
  const Mesh m = load_mesh(dir / "quad.obj");
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("missing_wood.png"), std::string::npos) << err;
  ASSERT_EQ(m.triangle_count(), 2u);
  EXPECT_EQ(m.materials.at(m.triangle_material[0]).texture, -1);
  EXPECT_TRUE(m.materials.at(m.triangle_material[0]).base_color.isApprox(Eigen::Vector3f(0.5f, 0.25f, 0.125f)));
  EXPECT_TRUE(m.textures.empty());
}

TEST(LoadMesh, CorruptFileIsAnErrorNamingIt) {
  const auto dir = make_temp_dir();
  write_file(dir / "broken.glb", std::string("glTF\x02\0\0\0garbage garbage garbage", 31));
  try {
    load_mesh(dir / "broken.glb");
    FAIL() << "expected ans::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("broken.glb"), std::string::npos) << e.what();
  }
  write_file(dir / "noise.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\nxx yy\n");
  EXPECT_THROW(load_mesh(dir / "noise.ply"), Error);
  EXPECT_THROW(load_mesh(dir / "does_not_exist.obj"), Error);
}

TEST(LoadMesh, NoTrianglesIsAnError) {
  const auto dir = make_temp_dir();
  write_file(dir / "lines.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nl 1 2\nl 2 3\n");
  try {
    load_mesh(dir / "lines.obj");
    FAIL() << "expected ans::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("lines.obj"), std::string::npos) << e.what();
  }
}

TEST(LoadMesh, DropsNonFiniteAndDegenerateTrianglesWithOneWarning) {
  const auto dir = make_temp_dir();
  write_file(dir / "bad.ply",
             "ply\nformat ascii 1.0\nelement vertex 7\nproperty float x\nproperty float y\nproperty float z\n"
             "element face 3\nproperty list uchar int vertex_indices\nend_header\n"
             "0 0 0\n1 0 0\n0 1 0\nnan 0 0\n2 0 0\n3 0 0\n4 0 0\n"
             "3 0 1 2\n3 0 1 3\n3 4 5 6\n");
  ::testing::internal::CaptureStderr();
  const Mesh m = load_mesh(dir / "bad.ply", {.up_axis = UpAxis::Z});
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(m.triangle_count(), 1u);
  EXPECT_EQ(m.positions.size(), 3u);  // unused and non-finite vertices are gone
  EXPECT_TRUE(m.bounds_max().allFinite());
  EXPECT_NE(err.find("dropped 2"), std::string::npos) << err;
}

// A 20-line IFC whose two placements name each other: assimp 5.2 follows the cycle until its stack overflows
// (SIGSEGV; found on a real building model, docs/RELIABILITY.md). The import runs in a child, so this process
// gets one error naming the file and goes on loading.
const char* kCyclicIfc =
    "ISO-10303-21;\nHEADER;\nFILE_DESCRIPTION(('ViewDefinition [CoordinationView]'),'2;1');\n"
    "FILE_NAME('loop.ifc','2026-12-20T00:00:00',(''),(''),'','','');\nFILE_SCHEMA(('IFC2X3'));\nENDSEC;\nDATA;\n"
    "#1=IFCCARTESIANPOINT((0.,0.,0.));\n#2=IFCDIRECTION((0.,0.,1.));\n#3=IFCDIRECTION((1.,0.,0.));\n"
    "#4=IFCAXIS2PLACEMENT3D(#1,#2,#3);\n#5=IFCLOCALPLACEMENT(#6,#4);\n#6=IFCLOCALPLACEMENT(#5,#4);\n"
    "#7=IFCGEOMETRICREPRESENTATIONCONTEXT($,'Model',3,1.E-5,#4,$);\n#8=IFCSIUNIT(*,.LENGTHUNIT.,$,.METRE.);\n"
    "#9=IFCUNITASSIGNMENT((#8));\n#13=IFCPERSON($,$,$,$,$,$,$,$);\n#14=IFCORGANIZATION($,$,$,$,$);\n"
    "#15=IFCPERSONANDORGANIZATION(#13,#14,$);\n#16=IFCAPPLICATION(#14,$,$,$);\n"
    "#17=IFCOWNERHISTORY(#15,#16,$,.ADDED.,$,$,$,0);\n"
    "#10=IFCPROJECT('0lY6P5Ur90TAQnnnI6wtnb',#17,'P',$,$,$,$,(#7),#9);\n"
    "#11=IFCSITE('0KMpiAlnb52RgQuM1CwVfd',#17,'S',$,$,#5,$,$,.ELEMENT.,$,$,$,$,$);\n"
    "#12=IFCRELAGGREGATES('1GO86xgv8B470LzUwG9dnQ',#17,$,$,#10,(#11));\nENDSEC;\nEND-ISO-10303-21;\n";

TEST(LoadMesh, AnImporterCrashIsAnErrorNamingTheFileAndTheProcessGoesOn) {
  const auto dir = make_temp_dir();
  write_file(dir / "loop.ifc", kCyclicIfc);
  try {
    load_mesh(dir / "loop.ifc");
    FAIL() << "expected ans::Error";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("loop.ifc"), std::string::npos) << what;
    // A signal in a plain build; under a sanitizer its report ends the child with an exit status instead.
    EXPECT_TRUE(what.find("assimp crashed reading it") != std::string::npos ||
                what.find("without a result") != std::string::npos)
        << what;
  }
  write_file(dir / "quad.obj", kQuadObj);
  EXPECT_EQ(load_mesh(dir / "quad.obj").triangle_count(), 2u);
  // The same file as IFC4 (what current BIM tools write, e.g. the KIT FZK-Haus) is named as such.
  std::string ifc4 = kCyclicIfc;
  ifc4.replace(ifc4.find("IFC2X3"), 6, "IFC4");
  write_file(dir / "house.ifc", ifc4);
  try {
    load_mesh(dir / "house.ifc");
    FAIL() << "expected ans::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("house.ifc: it is IFC4 and assimp reads IFC2X3 only"), std::string::npos)
        << e.what();
  }
}

TEST(LoadMesh, AHungImportIsStoppedAtTheTimeout) {
  // assimp's PLY reader spins forever on a header that never ends (tests/fuzz/corpus); load_mesh refuses such
  // headers before assimp sees them, the isolated import without that check shows what the timeout does.
  const auto dir = make_temp_dir();
  write_file(dir / "spin.ply", "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nprope");
  EXPECT_THROW(load_mesh(dir / "spin.ply"), Error);
  LoadOptions o;
  o.import_timeout_s = 1.0;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    detail::import_isolated(dir / "spin.ply", o);
    FAIL() << "expected ans::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("spin.ply: did not finish in 1 s"), std::string::npos) << e.what();
  }
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(30));
  o.import_timeout_s = -1.0;
  EXPECT_THROW(load_mesh(dir / "spin.ply", o), Error);
}

TEST(LoadMesh, TheIsolatedImportGivesWhatTheInProcessOneGives) {
  const auto dir = make_temp_dir();
  const std::string png = write_png(dir / "wood.png");
  write_file(dir / "tri.gltf", make_gltf(png));  // an embedded texture
  write_file(dir / "quad.obj", kQuadObj);         // a texture file beside it
  write_file(dir / "quad.mtl", "newmtl floor_wood\nKd 0.5 0.25 0.125\nmap_Kd wood.png\n");
  for (const char* name : {"tri.gltf", "quad.obj"}) {
    LoadOptions in_process;
    in_process.isolate = false;
    const Mesh a = load_mesh(dir / name, in_process), b = load_mesh(dir / name);
    ASSERT_EQ(a.positions.size(), b.positions.size()) << name;
    for (std::size_t i = 0; i < a.positions.size(); ++i) EXPECT_EQ(a.positions[i], b.positions[i]) << name;
    ASSERT_EQ(a.uvs.size(), b.uvs.size()) << name;
    for (std::size_t i = 0; i < a.uvs.size(); ++i) EXPECT_EQ(a.uvs[i], b.uvs[i]) << name;
    EXPECT_EQ(a.colors.size(), b.colors.size()) << name;
    EXPECT_EQ(a.indices, b.indices) << name;
    EXPECT_EQ(a.triangle_material, b.triangle_material) << name;
    ASSERT_EQ(a.materials.size(), b.materials.size()) << name;
    for (std::size_t i = 0; i < a.materials.size(); ++i) {
      EXPECT_EQ(a.materials[i].name, b.materials[i].name) << name;
      EXPECT_EQ(a.materials[i].base_color, b.materials[i].base_color) << name;
      EXPECT_EQ(a.materials[i].texture, b.materials[i].texture) << name;
    }
    ASSERT_EQ(a.textures.size(), 1u) << name;
    ASSERT_EQ(b.textures.size(), 1u) << name;
    EXPECT_EQ(a.textures[0].rgb, b.textures[0].rgb) << name;
    EXPECT_EQ(b.textures[0].width, 4) << name;
    EXPECT_EQ(b.source, (dir / name).string());
  }
}

TEST(LoadOptions, ParseUpAxis) {
  EXPECT_EQ(parse_up_axis("y"), UpAxis::Y);
  EXPECT_EQ(parse_up_axis("Z"), UpAxis::Z);
  EXPECT_THROW(parse_up_axis("x"), Error);
}

}  // namespace
}  // namespace ans::scene
