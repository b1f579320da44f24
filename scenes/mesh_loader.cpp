// assimp does the parsing (no hand-written OBJ/PLY parser); we flatten its node
// hierarchy into one world-space triangle list and validate it.
#include "scenes/mesh_loader.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/Importer.hpp>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "core/errors.h"
#include "core/output_file.h"

namespace mfrt::scenes {
namespace {

void appendNode(const aiScene& scene, const aiNode& node, const aiMatrix4x4& parent,
                core::TriangleMesh& out, const std::string& path) {
  const aiMatrix4x4 xform = parent * node.mTransformation;
  aiMatrix3x3 normalXform(xform);
  normalXform.Inverse().Transpose();
  for (unsigned m = 0; m < node.mNumMeshes; ++m) {
    const aiMesh& mesh = *scene.mMeshes[node.mMeshes[m]];
    if (!(mesh.mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;  // points/lines
    const std::uint32_t base = std::uint32_t(out.positions.size());
    const bool withNormals = mesh.HasNormals() && (out.positions.empty() || !out.normals.empty());
    if (!withNormals) out.normals.clear();
    for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
      const aiVector3D p = xform * mesh.mVertices[v];
      out.positions.emplace_back(p.x, p.y, p.z);
      if (withNormals) {
        aiVector3D n = normalXform * mesh.mNormals[v];
        n.Normalize();
        out.normals.emplace_back(n.x, n.y, n.z);
      }
    }
    for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
      const aiFace& face = mesh.mFaces[f];
      if (face.mNumIndices != 3) continue;  // degenerate points/lines left by triangulation
      for (int k = 0; k < 3; ++k) {
        if (face.mIndices[k] >= mesh.mNumVertices)
          throw SceneError(path + ": face " + std::to_string(f) + " of mesh '" +
                           mesh.mName.C_Str() + "' uses vertex " +
                           std::to_string(face.mIndices[k]) + " of " +
                           std::to_string(mesh.mNumVertices));
        out.indices.push_back(base + face.mIndices[k]);
      }
    }
  }
  for (unsigned c = 0; c < node.mNumChildren; ++c)
    appendNode(scene, *node.mChildren[c], xform, out, path);
}

/// assimp 5.2's PLY reader never returns on a header without `end_header` (it loops at
/// end of file; found by the mesh fuzzer), so a PLY file (magic "ply") must show the end of
/// its header within the first 64 KiB before assimp sees it.
void checkPlyHeader(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string head(65536, '\0');
  in.read(head.data(), std::streamsize(head.size()));
  head.resize(std::size_t(in.gcount()));
  if (head.compare(0, 3, "ply") != 0) return;
  std::size_t pos = 0;
  while ((pos = head.find("end_header", pos)) != std::string::npos) {
    const bool lineStart = pos > 0 && (head[pos - 1] == '\n' || head[pos - 1] == '\r');
    const std::size_t after = pos + 10;
    const bool lineEnd = after < head.size() && (head[after] == '\n' || head[after] == '\r' ||
                                                 head[after] == ' ' || head[after] == '\t');
    if (lineStart && lineEnd) return;
    pos = after;
  }
  throw IoError(path + ": cannot read mesh: PLY header has no end_header line (truncated or corrupt)");
}

/// Fails fast on files that cannot be the mesh their name says (assimp took 47 s to reject a
/// 2 GB file of zeros named .obj): a size cap, text formats (OBJ, ASCII STL/PLY headers, OFF)
/// without NUL bytes in their first 64 KiB, a .ply without its magic, a binary STL whose
/// triangle count does not give its size.
void checkLooksLikeAMesh(const std::string& path) {
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) throw IoError(path + ": cannot read the mesh file's size: " + ec.message());
  if (size > kMaxMeshFileBytes)
    throw IoError(path + ": mesh file is " + std::to_string(size) + " bytes; at most " +
                  std::to_string(kMaxMeshFileBytes >> 30) + " GiB are read");
  std::ifstream in(path, std::ios::binary);
  std::string head(65536, '\0');
  in.read(head.data(), std::streamsize(head.size()));
  head.resize(std::size_t(in.gcount()));
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  const bool hasNul = head.find('\0') != std::string::npos;
  if (!head.empty() && head.find_first_not_of('\0') == std::string::npos)
    throw IoError(path + ": not a mesh: its first " + std::to_string(head.size()) + " bytes are all zero");
  if ((ext == ".obj" || ext == ".off") && hasNul)
    throw IoError(path + ": not a text " + ext.substr(1) + " mesh: NUL bytes in its first " +
                  std::to_string(head.size()) + " bytes");
  if (ext == ".ply" && head.compare(0, 3, "ply") != 0)
    throw IoError(path + ": not a PLY mesh: it does not start with 'ply'");
  if (ext == ".stl" && head.compare(0, 5, "solid") != 0) {
    std::uint32_t n = 0;
    if (head.size() >= 84) std::memcpy(&n, head.data() + 80, 4);
    if (head.size() < 84 || 84 + 50 * std::uintmax_t(n) != size)
      throw IoError(path + ": not an STL mesh: " + std::to_string(size) + " bytes, but a binary STL of " +
                    std::to_string(n) + " triangles has " + std::to_string(84 + 50 * std::uintmax_t(n)));
  }
}

}  // namespace

core::TriangleMesh loadMeshFile(const std::string& path) {
  core::requireRegularFile(path, "mesh file");
  checkLooksLikeAMesh(path);
  checkPlyHeader(path);
  Assimp::Importer importer;
  // Keep vertices as written (no welding or normal generation): the mesh stays the one
  // the user gave, and invalid indices surface in validation instead of being "fixed".
  // Two passes: Debian's assimp aborts (ai_assert in TriangulateProcess) on a face with no
  // indices, e.g. a PLY face list of count 0 (found by the mesh fuzzer). So read and validate
  // first, reject empty faces here, and only then triangulate.
  const aiScene* scene = importer.ReadFile(path, aiProcess_ValidateDataStructure);
  if (!scene || (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) || !scene->mRootNode)
    throw IoError(path + ": cannot read mesh: " + importer.GetErrorString());
  for (unsigned m = 0; m < scene->mNumMeshes; ++m)
    for (unsigned f = 0; f < scene->mMeshes[m]->mNumFaces; ++f)
      if (scene->mMeshes[m]->mFaces[f].mNumIndices == 0)
        throw SceneError(path + ": face " + std::to_string(f) + " of mesh " + std::to_string(m) +
                         " has no vertex indices");
  scene = importer.ApplyPostProcessing(aiProcess_Triangulate | aiProcess_SortByPType);
  if (!scene || !scene->mRootNode)
    throw IoError(path + ": cannot read mesh: " + importer.GetErrorString());
  core::TriangleMesh mesh;
  appendNode(*scene, *scene->mRootNode, aiMatrix4x4(), mesh, path);
  if (mesh.indices.empty()) throw SceneError(path + ": the file holds no triangles");
  core::validateMesh(mesh, path);
  return mesh;
}

core::TriangleMesh makeTorus(double majorRadius, double minorRadius, int majorSegments,
                             int minorSegments) {
  if (!(majorRadius > 0.0 && minorRadius > 0.0) || majorSegments < 3 || minorSegments < 3)
    throw SceneError("torus: radii must be > 0 and segments >= 3");
  core::TriangleMesh mesh;
  constexpr double kTwoPi = 6.283185307179586;
  for (int i = 0; i < majorSegments; ++i) {
    const double u = kTwoPi * i / majorSegments;
    for (int j = 0; j < minorSegments; ++j) {
      const double v = kTwoPi * j / minorSegments;
      const DVec3 centre(majorRadius * std::cos(u), 0.0, majorRadius * std::sin(u));
      const DVec3 normal(std::cos(v) * std::cos(u), std::sin(v), std::cos(v) * std::sin(u));
      mesh.positions.emplace_back(centre + minorRadius * normal);
      mesh.normals.emplace_back(normal);
    }
  }
  auto id = [&](int i, int j) {
    return std::uint32_t((i % majorSegments) * minorSegments + (j % minorSegments));
  };
  for (int i = 0; i < majorSegments; ++i)
    for (int j = 0; j < minorSegments; ++j)
      mesh.indices.insert(mesh.indices.end(), {id(i, j), id(i + 1, j), id(i + 1, j + 1),
                                               id(i, j), id(i + 1, j + 1), id(i, j + 1)});
  return mesh;
}

core::TriangleMesh makeSphere(double radius, int segments) {
  if (!(radius > 0.0) || segments < 3) throw SceneError("sphere: radius must be > 0, segments >= 3");
  core::TriangleMesh mesh;
  constexpr double kPi = 3.141592653589793;
  const int rings = segments, sectors = 2 * segments;
  for (int r = 0; r <= rings; ++r) {
    const double theta = kPi * r / rings;
    for (int s = 0; s <= sectors; ++s) {
      const double phi = 2.0 * kPi * s / sectors;
      const DVec3 n(std::sin(theta) * std::cos(phi), std::cos(theta),
                    std::sin(theta) * std::sin(phi));
      mesh.positions.emplace_back(radius * n);
      mesh.normals.emplace_back(n);
    }
  }
  auto id = [&](int r, int s) { return std::uint32_t(r * (sectors + 1) + s); };
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < sectors; ++s) {
      if (r != 0) mesh.indices.insert(mesh.indices.end(), {id(r, s), id(r, s + 1), id(r + 1, s)});
      if (r != rings - 1)
        mesh.indices.insert(mesh.indices.end(), {id(r, s + 1), id(r + 1, s + 1), id(r + 1, s)});
    }
  return mesh;
}

core::TriangleMesh makeQuad(double size) {
  if (!(size > 0.0)) throw SceneError("quad: size must be > 0");
  const float h = float(size * 0.5);
  core::TriangleMesh mesh;
  mesh.positions = {{-h, -h, 0.0f}, {h, -h, 0.0f}, {h, h, 0.0f}, {-h, h, 0.0f}};
  mesh.normals.assign(4, Vec3(0.0f, 0.0f, 1.0f));
  mesh.indices = {0, 1, 2, 0, 2, 3};
  return mesh;
}

}  // namespace mfrt::scenes
