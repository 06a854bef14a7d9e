#include "common/scene/gltf_io.h"

#include <tiny_gltf.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <sstream>

#include "common/core/fileio.h"
#include "common/core/log.h"

namespace law::scene {
namespace {

using core::Result;
using core::Status;

constexpr const char* kRoomAttr = "_ROOM_ID";
constexpr const char* kCategoryAttr = "_CATEGORY_ID";
constexpr uint16_t kNoLabel16 = 0xFFFF;

double SrgbToLinear(uint8_t c) {
  double v = c / 255.0;
  return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4);
}
uint8_t LinearToSrgb(double v) {
  v = std::clamp(v, 0.0, 1.0);
  double s = v <= 0.0031308 ? v * 12.92 : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
  return static_cast<uint8_t>(std::lround(s * 255.0));
}

uint16_t ToLabel16(int32_t v) { return v < 0 ? kNoLabel16 : static_cast<uint16_t>(v); }
int32_t FromLabel16(uint32_t v) { return v == kNoLabel16 ? kNoLabel : static_cast<int32_t>(v); }

// Appends raw bytes as a buffer view (4-byte aligned) and returns its index.
int AddView(tinygltf::Model& m, const void* data, size_t bytes, int target) {
  auto& buf = m.buffers[0].data;
  while (buf.size() % 4) buf.push_back(0);
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = buf.size();
  view.byteLength = bytes;
  view.target = target;
  const auto* p = static_cast<const unsigned char*>(data);
  buf.insert(buf.end(), p, p + bytes);
  m.bufferViews.push_back(view);
  return static_cast<int>(m.bufferViews.size()) - 1;
}

int AddAccessor(tinygltf::Model& m, int view, int component, int type, size_t count) {
  tinygltf::Accessor a;
  a.bufferView = view;
  a.componentType = component;
  a.type = type;
  a.count = count;
  m.accessors.push_back(a);
  return static_cast<int>(m.accessors.size()) - 1;
}

}  // namespace

std::string SemanticsPathFor(const std::string& glb_path) {
  std::filesystem::path p(glb_path);
  return (p.parent_path() / (p.stem().string() + ".semantics.json")).string();
}

Result<std::string> EncodeGlb(const Mesh& mesh) {
  tinygltf::Model m;
  m.asset.version = "2.0";
  m.asset.generator = "law scene (LAW VLN-CE)";
  m.buffers.emplace_back();

  // Group triangles by colour (one material each); vertices are re-indexed per
  // primitive and split where one vertex carries two labels.
  std::map<Rgb, std::vector<size_t>> by_color;
  for (size_t t = 0; t < mesh.num_triangles(); ++t) by_color[mesh.labels[t].color].push_back(t);

  tinygltf::Mesh gmesh;
  for (const auto& [color, tris] : by_color) {
    std::map<std::tuple<uint32_t, int32_t, int32_t>, uint32_t> remap;
    std::vector<float> pos, nrm;
    std::vector<uint16_t> room, cat;
    std::vector<uint32_t> idx;
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t t : tris) {
      const auto& l = mesh.labels[t];
      Vec3 n = mesh.TriangleNormal(t);
      for (uint32_t v : mesh.triangles[t]) {
        auto key = std::make_tuple(v, l.room, l.category);
        auto it = remap.find(key);
        if (it == remap.end()) {
          it = remap.emplace(key, static_cast<uint32_t>(room.size())).first;
          const Vec3& p = mesh.positions[v];
          for (int k = 0; k < 3; ++k) {
            pos.push_back(p[k]);
            nrm.push_back(n[k]);
            lo[k] = std::min(lo[k], p[k]);
            hi[k] = std::max(hi[k], p[k]);
          }
          room.push_back(ToLabel16(l.room));
          cat.push_back(ToLabel16(l.category));
        }
        idx.push_back(it->second);
      }
    }
    tinygltf::Material mat;
    mat.name = fmt::format("rgb_{}_{}_{}", color[0], color[1], color[2]);
    mat.pbrMetallicRoughness.baseColorFactor = {SrgbToLinear(color[0]), SrgbToLinear(color[1]), SrgbToLinear(color[2]),
                                                1.0};
    mat.pbrMetallicRoughness.metallicFactor = 0.0;
    mat.pbrMetallicRoughness.roughnessFactor = 0.9;
    m.materials.push_back(mat);

    const size_t nv = room.size();
    tinygltf::Primitive prim;
    prim.mode = TINYGLTF_MODE_TRIANGLES;
    prim.material = static_cast<int>(m.materials.size()) - 1;
    prim.indices = AddAccessor(m, AddView(m, idx.data(), idx.size() * 4, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER),
                               TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, idx.size());
    int pa = AddAccessor(m, AddView(m, pos.data(), pos.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER),
                         TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, nv);
    m.accessors[pa].minValues = {lo[0], lo[1], lo[2]};
    m.accessors[pa].maxValues = {hi[0], hi[1], hi[2]};
    prim.attributes["POSITION"] = pa;
    prim.attributes["NORMAL"] = AddAccessor(m, AddView(m, nrm.data(), nrm.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER),
                                            TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, nv);
    prim.attributes[kRoomAttr] = AddAccessor(m, AddView(m, room.data(), room.size() * 2, TINYGLTF_TARGET_ARRAY_BUFFER),
                                             TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_SCALAR, nv);
    prim.attributes[kCategoryAttr] =
        AddAccessor(m, AddView(m, cat.data(), cat.size() * 2, TINYGLTF_TARGET_ARRAY_BUFFER),
                    TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_SCALAR, nv);
    gmesh.primitives.push_back(prim);
  }
  while (m.buffers[0].data.size() % 4) m.buffers[0].data.push_back(0);
  gmesh.name = "house";
  m.meshes.push_back(gmesh);
  tinygltf::Node node;
  node.mesh = 0;
  node.name = "house";
  m.nodes.push_back(node);
  tinygltf::Scene gscene;
  gscene.nodes = {0};
  m.scenes.push_back(gscene);
  m.defaultScene = 0;

  std::ostringstream out;
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToStream(&m, out, /*prettyPrint=*/false, /*writeBinary=*/true))
    return Status::Internal("tinygltf failed to encode the scene");
  return out.str();
}

Status WriteScene(const Scene& scene, const std::string& glb_path) {
  if (scene.mesh.labels.size() != scene.mesh.triangles.size())
    return Status::InvalidArgument("mesh has {} triangles but {} labels", scene.mesh.triangles.size(),
                                   scene.mesh.labels.size());
  LAW_ASSIGN_OR_RETURN(std::string bytes, EncodeGlb(scene.mesh));
  LAW_RETURN_IF_ERROR(core::WriteFileAtomic(glb_path, bytes));
  if (scene.semantics)
    LAW_RETURN_IF_ERROR(core::WriteFileAtomic(SemanticsPathFor(glb_path), SemanticsToJson(*scene.semantics)));
  return Status::Ok();
}

namespace {

// Component k of an element at p, as a T (unaligned, little-endian as glTF).
template <typename T>
double Component(const unsigned char* p, int k) {
  T v;
  std::memcpy(&v, p + sizeof(T) * k, sizeof(T));
  return static_cast<double>(v);
}

// Checked access to an accessor's elements; every offset is validated against
// its buffer view and buffer before any byte is read.
struct AccessorView {
  const unsigned char* data = nullptr;
  size_t count = 0;
  size_t stride = 0;
  int component = 0;
  int components = 0;  // per element

  double Get(size_t i, int k) const {
    const unsigned char* p = data + i * stride;
    switch (component) {
      case TINYGLTF_COMPONENT_TYPE_FLOAT:
        return Component<float>(p, k);
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
        return Component<uint32_t>(p, k);
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
        return Component<uint16_t>(p, k);
      case TINYGLTF_COMPONENT_TYPE_SHORT:
        return Component<int16_t>(p, k);
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
        return Component<uint8_t>(p, k);
      case TINYGLTF_COMPONENT_TYPE_BYTE:
        return Component<int8_t>(p, k);
      default:
        return 0;
    }
  }
};

Result<AccessorView> ViewOf(const tinygltf::Model& m, int index, const std::string& what) {
  if (index < 0 || index >= static_cast<int>(m.accessors.size()))
    return Status::Corruption("{}: accessor index {} out of range ({} accessors)", what, index, m.accessors.size());
  const auto& a = m.accessors[index];
  if (a.sparse.isSparse) return Status::Corruption("{}: sparse accessors are not supported", what);
  if (a.bufferView < 0 || a.bufferView >= static_cast<int>(m.bufferViews.size()))
    return Status::Corruption("{}: accessor {} has buffer view {} of {}", what, index, a.bufferView,
                              m.bufferViews.size());
  const auto& v = m.bufferViews[a.bufferView];
  if (v.buffer < 0 || v.buffer >= static_cast<int>(m.buffers.size()))
    return Status::Corruption("{}: buffer view {} names buffer {} of {}", what, a.bufferView, v.buffer,
                              m.buffers.size());
  const auto& buf = m.buffers[v.buffer].data;
  int csize = tinygltf::GetComponentSizeInBytes(a.componentType);
  int ncomp = tinygltf::GetNumComponentsInType(a.type);
  if (csize <= 0 || ncomp <= 0)
    return Status::Corruption("{}: accessor {} has component type {} / type {}", what, index, a.componentType, a.type);
  AccessorView out;
  out.count = a.count;
  out.component = a.componentType;
  out.components = ncomp;
  size_t elem = static_cast<size_t>(csize) * ncomp;
  out.stride = v.byteStride ? v.byteStride : elem;
  if (v.byteOffset + v.byteLength > buf.size())
    return Status::Corruption("{}: buffer view {} spans [{}, {}) but buffer {} has {} bytes", what, a.bufferView,
                              v.byteOffset, v.byteOffset + v.byteLength, v.buffer, buf.size());
  size_t need = a.count == 0 ? 0 : a.byteOffset + (a.count - 1) * out.stride + elem;
  if (need > v.byteLength)
    return Status::Corruption("{}: accessor {} needs {} bytes but its buffer view has {}", what, index, need,
                              v.byteLength);
  out.data = buf.data() + v.byteOffset + a.byteOffset;
  return out;
}

Eigen::Affine3d NodeTransform(const tinygltf::Node& n) {
  Eigen::Affine3d t = Eigen::Affine3d::Identity();
  if (n.matrix.size() == 16) {
    Eigen::Matrix4d mat;
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) mat(r, c) = n.matrix[c * 4 + r];
    t.matrix() = mat;
    return t;
  }
  if (n.translation.size() == 3) t.translate(Eigen::Vector3d(n.translation[0], n.translation[1], n.translation[2]));
  if (n.rotation.size() == 4)
    t.rotate(Eigen::Quaterniond(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]).normalized());
  if (n.scale.size() == 3) t.scale(Eigen::Vector3d(n.scale[0], n.scale[1], n.scale[2]));
  return t;
}

// Colour of a material: base colour factor times the mean of its base colour
// texture, if that texture decoded.
Rgb MaterialColor(const tinygltf::Model& m, int material) {
  if (material < 0 || material >= static_cast<int>(m.materials.size())) return {160, 160, 160};
  const auto& pbr = m.materials[material].pbrMetallicRoughness;
  double f[3] = {1, 1, 1};
  for (int k = 0; k < 3 && k < static_cast<int>(pbr.baseColorFactor.size()); ++k) f[k] = pbr.baseColorFactor[k];
  int tex = pbr.baseColorTexture.index;
  if (tex >= 0 && tex < static_cast<int>(m.textures.size())) {
    int src = m.textures[tex].source;
    if (src >= 0 && src < static_cast<int>(m.images.size())) {
      const auto& img = m.images[src];
      if (!img.image.empty() && img.component >= 3 && img.bits == 8) {
        double sum[3] = {0, 0, 0};
        size_t n = 0, px = img.image.size() / img.component;
        size_t step = std::max<size_t>(1, px / 4096);
        for (size_t i = 0; i < px; i += step, ++n)
          for (int k = 0; k < 3; ++k) sum[k] += SrgbToLinear(img.image[i * img.component + k]);
        for (int k = 0; k < 3; ++k) f[k] *= n ? sum[k] / n : 1.0;
      }
    }
  }
  return {LinearToSrgb(f[0]), LinearToSrgb(f[1]), LinearToSrgb(f[2])};
}

// Decodes images when it can; a texture it cannot decode only loses its colour.
bool LenientImageLoader(tinygltf::Image* image, const int index, std::string* err, std::string* warn, int w, int h,
                        const unsigned char* bytes, int size, void* user) {
  std::string e;
  if (!tinygltf::LoadImageData(image, index, &e, warn, w, h, bytes, size, user) && warn)
    *warn += "image " + std::to_string(index) + " not decoded: " + e + "\n";
  return true;
}

// A label attribute's value at `vertex`: an integer in [0, 0xFFFF] (0xFFFF: none, as
// WriteScene writes them); a file of another writer may hold any number there.
Result<int32_t> LabelOf(const AccessorView& v, uint32_t vertex, const std::string& what, const char* attr) {
  const double x = v.Get(vertex, 0);
  if (!(x >= 0 && x <= kNoLabel16) || x != std::floor(x))
    return Status::Corruption("{}: {} of vertex {} is {}, not a label (an integer in [0, {}])", what, attr, vertex, x,
                              kNoLabel16);
  return FromLabel16(static_cast<uint32_t>(x));
}

Status AddPrimitive(const tinygltf::Model& m, const tinygltf::Primitive& prim, const Eigen::Affine3d& xf,
                    const Eigen::Matrix3d& up, const std::string& what, Mesh* mesh) {
  auto pit = prim.attributes.find("POSITION");
  if (pit == prim.attributes.end()) return Status::Corruption("{}: primitive has no POSITION", what);
  LAW_ASSIGN_OR_RETURN(AccessorView pos, ViewOf(m, pit->second, what + " POSITION"));
  if (pos.components != 3 || pos.component != TINYGLTF_COMPONENT_TYPE_FLOAT)
    return Status::Corruption("{}: POSITION must be float VEC3 (component type {}, {} components)", what, pos.component,
                              pos.components);
  std::optional<AccessorView> room, cat;
  if (auto it = prim.attributes.find(kRoomAttr); it != prim.attributes.end()) {
    LAW_ASSIGN_OR_RETURN(room, ViewOf(m, it->second, what + " " + kRoomAttr));
    if (room->count != pos.count)
      return Status::Corruption("{}: {} count {} != POSITION count {}", what, kRoomAttr, room->count, pos.count);
  }
  if (auto it = prim.attributes.find(kCategoryAttr); it != prim.attributes.end()) {
    LAW_ASSIGN_OR_RETURN(cat, ViewOf(m, it->second, what + " " + kCategoryAttr));
    if (cat->count != pos.count)
      return Status::Corruption("{}: {} count {} != POSITION count {}", what, kCategoryAttr, cat->count, pos.count);
  }
  std::vector<uint32_t> idx;
  if (prim.indices >= 0) {
    LAW_ASSIGN_OR_RETURN(AccessorView iv, ViewOf(m, prim.indices, what + " indices"));
    if (iv.components != 1) return Status::Corruption("{}: indices must be scalar", what);
    idx.resize(iv.count);
    for (size_t i = 0; i < iv.count; ++i) {
      double v = iv.Get(i, 0);
      if (v < 0 || v >= static_cast<double>(pos.count))
        return Status::Corruption("{}: index {} = {} out of range ({} vertices)", what, i, v, pos.count);
      idx[i] = static_cast<uint32_t>(v);
    }
  } else {
    idx.resize(pos.count);
    for (size_t i = 0; i < pos.count; ++i) idx[i] = static_cast<uint32_t>(i);
  }
  if (idx.size() % 3) return Status::Corruption("{}: {} indices is not a multiple of 3", what, idx.size());
  const uint32_t base = static_cast<uint32_t>(mesh->positions.size());
  for (size_t i = 0; i < pos.count; ++i) {
    Eigen::Vector3d p(pos.Get(i, 0), pos.Get(i, 1), pos.Get(i, 2));
    if (!p.allFinite()) return Status::Corruption("{}: vertex {} is not finite", what, i);
    // A node's transform can take a finite vertex out of float range (or to NaN).
    const Eigen::Vector3d q = up * (xf * p);
    if (!q.allFinite() || q.cwiseAbs().maxCoeff() > std::numeric_limits<float>::max())
      return Status::Corruption("{}: vertex {} is ({}, {}, {}) after its node's transform, not a finite float", what, i,
                                q.x(), q.y(), q.z());
    mesh->positions.push_back(q.cast<float>());
  }
  const Rgb color = MaterialColor(m, prim.material);
  for (size_t t = 0; t < idx.size(); t += 3) {
    mesh->triangles.push_back({base + idx[t], base + idx[t + 1], base + idx[t + 2]});
    TriangleLabel l;
    l.color = color;
    if (room) {
      LAW_ASSIGN_OR_RETURN(l.room, LabelOf(*room, idx[t], what, kRoomAttr));
    }
    if (cat) {
      LAW_ASSIGN_OR_RETURN(l.category, LabelOf(*cat, idx[t], what, kCategoryAttr));
    }
    mesh->labels.push_back(l);
  }
  return Status::Ok();
}

}  // namespace

Result<Scene> LoadScene(const std::string& path, const LoadOptions& options) {
  LAW_ASSIGN_OR_RETURN(std::string bytes, core::ReadFile(path));
  if (bytes.empty()) return Status::Corruption("{}: file is empty", path);
  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(LenientImageLoader, nullptr);
  std::string err, warn;
  bool ok;
  const std::string base = std::filesystem::path(path).parent_path().string();
  if (bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0) {
    if (bytes.size() < 20) return Status::Corruption("{}: truncated glb header ({} bytes)", path, bytes.size());
    uint32_t declared;
    std::memcpy(&declared, bytes.data() + 8, 4);
    if (declared != bytes.size())
      return Status::Corruption("{}: glb header declares {} bytes but the file has {} (truncated?)", path, declared,
                                bytes.size());
    ok = loader.LoadBinaryFromMemory(&model, &err, &warn, reinterpret_cast<const unsigned char*>(bytes.data()),
                                     static_cast<unsigned int>(bytes.size()), base);
  } else {
    ok = loader.LoadASCIIFromString(&model, &err, &warn, bytes.data(), static_cast<unsigned int>(bytes.size()), base);
  }
  if (!warn.empty()) core::Logger("scene")->debug("{}: {}", path, warn);
  if (!ok) return Status::Corruption("{}: not a readable glTF: {}", path, err.empty() ? "unknown error" : err);

  Eigen::Matrix3d up = Eigen::Matrix3d::Identity();
  if (options.up_axis == 'z')
    up << 1, 0, 0, 0, 0, 1, 0, -1, 0;  // (x, y, z) -> (x, z, -y)
  else if (options.up_axis != 'y')
    return Status::InvalidArgument("up axis must be 'y' or 'z', got '{}'", options.up_axis);

  Scene scene;
  std::vector<int> roots;
  if (!model.scenes.empty()) {
    int s =
        model.defaultScene >= 0 && model.defaultScene < static_cast<int>(model.scenes.size()) ? model.defaultScene : 0;
    roots = model.scenes[s].nodes;
  } else {
    for (int i = 0; i < static_cast<int>(model.nodes.size()); ++i) roots.push_back(i);
  }
  Status status;
  std::function<void(int, const Eigen::Affine3d&, int)> visit = [&](int n, const Eigen::Affine3d& parent, int depth) {
    if (!status.ok()) return;
    if (n < 0 || n >= static_cast<int>(model.nodes.size()) || depth > 64) {
      status = Status::Corruption("{}: node index {} invalid or hierarchy too deep", path, n);
      return;
    }
    const auto& node = model.nodes[n];
    Eigen::Affine3d xf = parent * NodeTransform(node);
    if (node.mesh >= 0) {
      if (node.mesh >= static_cast<int>(model.meshes.size())) {
        status = Status::Corruption("{}: node {} names mesh {} of {}", path, n, node.mesh, model.meshes.size());
        return;
      }
      const auto& gm = model.meshes[node.mesh];
      for (size_t p = 0; p < gm.primitives.size() && status.ok(); ++p) {
        const auto& prim = gm.primitives[p];
        if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != -1) continue;  // points, lines, strips
        status =
            AddPrimitive(model, prim, xf, up, fmt::format("{}: mesh {} primitive {}", path, node.mesh, p), &scene.mesh);
      }
    }
    for (int c : node.children) visit(c, xf, depth + 1);
  };
  for (int r : roots) visit(r, Eigen::Affine3d::Identity(), 0);
  LAW_RETURN_IF_ERROR(status);
  if (scene.mesh.triangles.empty()) return Status::Corruption("{}: scene has no triangles", path);

  if (options.read_semantics) {
    std::string side = SemanticsPathFor(path);
    if (std::filesystem::exists(side)) {
      LAW_ASSIGN_OR_RETURN(std::string text, core::ReadFile(side));
      LAW_ASSIGN_OR_RETURN(scene.semantics, SemanticsFromJson(text, side));
    }
  }
  return scene;
}

}  // namespace law::scene
