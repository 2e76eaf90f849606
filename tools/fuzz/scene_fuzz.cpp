// libFuzzer target: bytes as a simulator scene file (deploy/scenes/*.textproto), through
// load_scene_file() and build_world() as robot_sim and `proxfusion sim-render` call them, then a
// few rays against every object (the finger sensors' use of the meshes).
//
// Mesh paths are kept pointing at real files: each mesh object gets the OBJ text that follows a
// line "#--- obj" in the input (so that the OBJ reader is fuzzed too), else a small cube, or now
// and then (by a hash of the path and id the text gives) one of the shared data's scans. A ConfigError (or a mesh
// error) is the expected outcome of a bad file; a crash, hang or sanitizer report is a bug.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "proxfusion/robot_sim/scene.h"

namespace {

namespace sim = proxfusion::sim;

const std::string& work_dir() {
  static const std::string dir = [] {
    const std::string d = "/tmp/proxfusion_scene_fuzz_" + std::to_string(getpid());
    if (std::system(("mkdir -p " + d).c_str()) != 0) std::abort();
    return d;
  }();
  return dir;
}

void write_file(const std::string& path, const std::string& text) {
  FILE* file = std::fopen(path.c_str(), "wb");
  if (!file) std::abort();
  std::fwrite(text.data(), 1, text.size(), file);
  std::fclose(file);
}

// A 5 cm cube: most mesh objects get it, so that an input costs milliseconds, not the second a
// 16k-triangle scan takes with ASan (its BVH is built for every world).
const std::string& small_mesh() {
  static const std::string path = [] {
    const std::string p = work_dir() + "/cube.obj";
    write_file(p,
               "v -0.025 -0.025 0\nv 0.025 -0.025 0\nv 0.025 0.025 0\nv -0.025 0.025 0\n"
               "v -0.025 -0.025 0.05\nv 0.025 -0.025 0.05\nv 0.025 0.025 0.05\nv -0.025 0.025 0.05\n"
               "f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\n"
               "f 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n");
    return p;
  }();
  return path;
}

void point_meshes_at_real_files(proxfusion::pb::SceneObject* object, bool have_inline_obj) {
  if (!object->has_mesh()) return;
  static const std::vector<std::string> shared = {
      sim::shared_data_dir() + "/ycb/025_mug/mug_visual.obj",
      sim::shared_data_dir() + "/ycb/024_bowl/bowl_visual.obj",
      sim::shared_data_dir() + "/ycb/005_tomato_soup_can/tomato_soup_can_visual.obj",
  };
  // 3 in 32 one of the shared scans; else the inline OBJ when there is one, or the small cube.
  const size_t pick = std::hash<std::string>()(object->id() + "/" + object->mesh().path()) % 32;
  if (pick < shared.size()) {
    object->mutable_mesh()->set_path(shared[pick]);
  } else {
    object->mutable_mesh()->set_path(have_inline_obj ? work_dir() + "/inline.obj" : small_mesh());
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  std::string scene_text = bytes, obj_text;
  const size_t split = bytes.find("\n#--- obj\n");
  if (split != std::string::npos) {
    scene_text = bytes.substr(0, split + 1);
    obj_text = bytes.substr(split + 10);
  }
  const std::string scene_path = work_dir() + "/scene.textproto";
  write_file(scene_path, scene_text);
  if (!obj_text.empty()) write_file(work_dir() + "/inline.obj", obj_text);

  sim::SceneFile file;
  try {
    file = sim::load_scene_file(scene_path);
  } catch (const proxfusion::ConfigError&) {
    return 0;
  }
  for (auto& object : *file.scene->mutable_object()) point_meshes_at_real_files(&object, !obj_text.empty());
  for (auto& layout : *file.scene->mutable_random_layout()) {
    point_meshes_at_real_files(layout.mutable_template_object(), !obj_text.empty());
  }

  // Meshes are cached across inputs as in the service (the inline OBJ changes with every input,
  // so it is never cached); the cache starts again when it holds a few meshes.
  static std::unique_ptr<sim::MeshCache> meshes;
  static int loads = 0;
  if (!meshes || ++loads > 16 || !obj_text.empty()) {
    meshes = std::make_unique<sim::MeshCache>();
    loads = 0;
  }
  sim::World world;
  try {
    world = sim::build_world(file, file.scene->seed(), *meshes);
  } catch (const proxfusion::ConfigError&) {
    return 0;
  }

  // Rays from the camera at each object's centroid, and from above it, as sensors cast them.
  for (const sim::SimObject& object : world.objects) {
    const proxfusion::Isometry3 X_ObjectBase = object.X_BaseObject.inverse();
    const proxfusion::Vector3 target = object.centroid_in_object;
    for (const proxfusion::Vector3& from : {proxfusion::Vector3(X_ObjectBase * world.X_BaseCamera.translation()),
                                            proxfusion::Vector3(target.x(), target.y(), 1.0)}) {
      const proxfusion::Vector3 direction = (target - from).normalized();
      if (!direction.allFinite()) continue;
      (void)object.bvh->cast(from, direction, 10.0);
    }
  }
  return 0;
}
