#include <cstdio>
#include <filesystem>

#include "common/image/image.h"
#include "common/scene/gltf_io.h"
#include "common/scene/house_generator.h"
#include "common/sim/world.h"
#include "common/viz/topdown_map.h"
#include "tools/commands.h"

namespace law::tools {
namespace {
int g_exit = 0;
}

void Finish(const core::Status& status) {
  if (!status.ok()) {
    std::fprintf(stderr, "error: %s\n", status.ToString().c_str());
    g_exit = 1;
  }
}
int ExitCode() { return g_exit; }

namespace {

struct GenArgs {
  uint64_t seed = 0;
  std::string out;
  int floors = 1;
  int min_rooms = 4, max_rooms = 12;
  std::string name;
  bool no_furniture = false;
};

core::Status RunGen(const GenArgs& a) {
  scene::HouseOptions o;
  o.seed = a.seed;
  o.floors = a.floors;
  o.min_rooms = a.min_rooms;
  o.max_rooms = a.max_rooms;
  o.furnish = !a.no_furniture;
  LAW_ASSIGN_OR_RETURN(scene::Scene s, scene::GenerateHouse(o));
  std::error_code ec;
  std::filesystem::create_directories(a.out, ec);
  if (ec) return core::Status::IoError("cannot create '{}': {}", a.out, ec.message());
  std::string name = a.name.empty() ? "house_" + std::to_string(a.seed) : a.name;
  std::string path = (std::filesystem::path(a.out) / (name + ".glb")).string();
  LAW_RETURN_IF_ERROR(scene::WriteScene(s, path));
  std::printf("wrote %s (%zu triangles, %zu rooms, %zu doors, %zu objects) and %s\n", path.c_str(),
              s.mesh.num_triangles(), s.semantics->rooms.size(), s.semantics->doors.size(), s.semantics->objects.size(),
              scene::SemanticsPathFor(path).c_str());
  return core::Status::Ok();
}

struct SceneFileArgs {
  std::string scene;
  std::string out;
  char up_axis = 'y';
};

struct RenderArgs : SceneFileArgs {
  std::vector<float> position;
  float heading_deg = 0;
  int width = 256, height = 256;
  float hfov = 90;
};

sim::WorldOptions OptionsFor(const SceneFileArgs& a) {
  sim::WorldOptions o;
  o.load.up_axis = a.up_axis;
  return o;
}

core::Status RunRender(const RenderArgs& a) {
  LAW_ASSIGN_OR_RETURN(auto world, sim::World::Load(a.scene, OptionsFor(a)));
  geometry::Pose pose;
  if (a.position.size() == 3) {
    pose.position = geometry::Vec3(a.position[0], a.position[1], a.position[2]);
  } else {
    core::Rng rng(0);
    pose.position = world->navmesh().RandomNavigablePoint(rng);
  }
  pose.rotation = geometry::QuatFromHeading(geometry::DegToRad(a.heading_deg));
  render::CameraSpec cam;
  cam.width = a.width;
  cam.height = a.height;
  cam.hfov_deg = a.hfov;
  std::vector<float> depth(static_cast<size_t>(cam.width) * cam.height);
  image::Image rgb(cam.width, cam.height);
  LAW_RETURN_IF_ERROR(world->renderer().Render(pose, cam, depth.data(), rgb.pixels.data()));
  image::Image both(cam.width * 2, cam.height);
  both.Blit(rgb, 0, 0);
  both.Blit(image::DepthToImage(depth.data(), cam.width, cam.height), cam.width, 0);
  LAW_RETURN_IF_ERROR(image::WritePng(a.out, both));
  std::printf("wrote %s: RGB | depth from (%.2f, %.2f, %.2f) heading %.1f deg, %dx%d, hfov %.0f\n", a.out.c_str(),
              pose.position.x(), pose.position.y(), pose.position.z(), a.heading_deg, cam.width, cam.height,
              cam.hfov_deg);
  return core::Status::Ok();
}

struct MapArgs : SceneFileArgs {
  float ppm = 40;
};

core::Status RunMap(const MapArgs& a) {
  LAW_ASSIGN_OR_RETURN(auto world, sim::World::Load(a.scene, OptionsFor(a)));
  viz::MapOptions mo;
  mo.pixels_per_meter = a.ppm;
  viz::TopDownMap map(world->scene(), &world->navmesh(), mo);
  LAW_RETURN_IF_ERROR(map.Save(a.out));
  const auto& nav = world->navmesh();
  std::printf("wrote %s: %d floor(s), navmesh %d polygons, %d island(s), largest %.1f m^2\n", a.out.c_str(),
              map.num_floors(), nav.num_polygons(), nav.num_islands(), nav.IslandArea(0));
  return core::Status::Ok();
}

void AddSceneFileOptions(CLI::App* c, SceneFileArgs* a) {
  c->add_option("--scene", a->scene, "scene file (.glb or .gltf)")->required();
  c->add_option("--out", a->out, "output PNG")->required();
  c->add_option("--up-axis", a->up_axis, "'y' (default) or 'z' for Matterport3D/HM3D exports")
      ->check(CLI::IsMember({'y', 'z'}));
}

}  // namespace

void RegisterSceneCommands(CLI::App& app) {
  auto* scene_cmd = app.add_subcommand("scene", "generate, render and map scenes");
  scene_cmd->require_subcommand(1);

  auto gen = std::make_shared<GenArgs>();
  auto* g = scene_cmd->add_subcommand("gen", "generate a procedural house (.glb + .semantics.json)");
  g->add_option("--seed", gen->seed, "house seed")->required();
  g->add_option("--out", gen->out, "output directory")->required();
  g->add_option("--floors", gen->floors, "1 or 2 (stairs join the floors)")->check(CLI::Range(1, 2));
  g->add_option("--min-rooms", gen->min_rooms, "fewest rooms")->check(CLI::Range(2, 16));
  g->add_option("--max-rooms", gen->max_rooms, "most rooms")->check(CLI::Range(2, 16));
  g->add_option("--name", gen->name, "file stem (default house_SEED)");
  g->add_flag("--no-furniture", gen->no_furniture, "rooms, doors and stairs only");
  g->callback([gen] { Finish(RunGen(*gen)); });

  auto ren = std::make_shared<RenderArgs>();
  auto* r = scene_cmd->add_subcommand("render", "render RGB and depth side by side from a pose");
  AddSceneFileOptions(r, ren.get());
  r->add_option("--position", ren->position, "x,y,z of the agent's base (default: a random navigable point)")
      ->delimiter(',')
      ->expected(3);
  r->add_option("--heading", ren->heading_deg, "degrees about +y; 0 looks along -z");
  r->add_option("--width", ren->width, "pixels")->check(CLI::Range(1, 8192));
  r->add_option("--height", ren->height, "pixels")->check(CLI::Range(1, 8192));
  r->add_option("--hfov", ren->hfov, "horizontal field of view, degrees");
  r->callback([ren] { Finish(RunRender(*ren)); });

  auto mp = std::make_shared<MapArgs>();
  auto* m = scene_cmd->add_subcommand("map", "top-down map: rooms named, doors, objects, navmesh");
  AddSceneFileOptions(m, mp.get());
  m->add_option("--pixels-per-meter", mp->ppm, "map scale")->check(CLI::Range(5.0f, 200.0f));
  m->callback([mp] { Finish(RunMap(*mp)); });
}

}  // namespace law::tools
