// `fsdvln world render`: one first-person frame of a world (and its GL depth) as PNG.
#include <CLI/CLI.hpp>
#include <cmath>

#include "core/error.h"
#include "core/text.h"
#include "render/gl_context.h"
#include "render/image_io.h"
#include "render/scene_renderer.h"
#include "tools/command.h"
#include "tools/outputs.h"
#include "tools/parse_args.h"
#include "worlds/world_json.h"

namespace {

void setupWorldRender(CLI::App& parent) {
  struct Args {
    std::string world, pose, size, out, depth, depth_mm;
    fsd::worlds::CameraConfig camera;  // the defaults; --size is parsed into it
    bool no_fog = false;
  };
  auto args = std::make_shared<Args>();
  const fsd::worlds::CameraConfig& camera = args->camera;
  args->size = fsd::format("%dx%d", camera.width, camera.height);
  auto byDefault = [](double v) { return fsd::format(" (default %g)", v); };
  CLI::App* cmd = parent.add_subcommand(
      "render", "Render one first-person RGB frame of a world (OSMesa, no display needed)");
  cmd->add_option("--world", args->world, "world file (fsdvln.world/1)")->required();
  cmd->add_option("--pose", args->pose, "camera position and heading: x,y,z,yaw_deg")->required();
  cmd->add_option("--pitch", args->camera.pitch_deg,
                  "pitch in degrees, negative looks down" + byDefault(camera.pitch_deg));
  cmd->add_option("--fov", args->camera.fov_deg,
                  "horizontal field of view in degrees" + byDefault(camera.fov_deg));
  cmd->add_option("--size", args->size, "image size WxH (default " + args->size + ")");
  cmd->add_option("--max-range", args->camera.max_range,
                  "depth: farthest range in metres" + byDefault(camera.max_range));
  cmd->add_flag("--no-fog", args->no_fog, "draw without distance fog");
  cmd->add_option("--out", args->out, "RGB frame, PNG")->required();
  cmd->add_option("--depth", args->depth, "also write GL depth, colour-mapped for people, PNG");
  cmd->add_option("--depth-mm", args->depth_mm, "also write GL depth as 16-bit millimetres, PNG");
  cmd->callback([args] {
    const auto pose = fsd::tools::parsePose("--pose", args->pose);
    const auto size = fsd::tools::parseNumberList("--size", args->size, 2, "WxH", 'x');
    if (size[0] < 1 || size[1] < 1 || size[0] > 8192 || size[1] > 8192 ||
        size[0] != std::floor(size[0]) || size[1] != std::floor(size[1])) {
      throw fsd::tools::FlagError("--size: expected whole numbers from 1 to 8192, got '" +
                                  fsd::printable(args->size, 200) + "'");
    }
    fsd::worlds::CameraConfig cc = args->camera;
    cc.width = static_cast<int>(size[0]);
    cc.height = static_cast<int>(size[1]);
    const fsd::worlds::Camera camera =
        fsd::tools::fieldsAsFlags({{"camera: fov_deg", "--fov"},
                                   {"camera: pitch_deg", "--pitch"},
                                   {"camera: max_range", "--max-range"}},
                                  [&] { return fsd::worlds::Camera(cc); });
    // Every path is checked before the world is read, and nothing is renamed into place until
    // every image was written: a bad --depth leaves no --out behind.
    fsd::tools::OutputFiles outputs;
    const std::string out = outputs.add("--out", args->out);
    const std::string depth = args->depth.empty() ? "" : outputs.add("--depth", args->depth);
    const std::string depth_mm =
        args->depth_mm.empty() ? "" : outputs.add("--depth-mm", args->depth_mm);
    const auto world = fsd::worlds::loadWorld(args->world);

    auto context = fsd::render::GlContext::create();
    fsd::render::SceneRendererConfig rc;
    if (args->no_fog) rc.fog_distance_m = 0;
    fsd::render::SceneRenderer renderer(world, rc);
    const bool want_depth = !depth.empty() || !depth_mm.empty();
    const fsd::worlds::Pose p{pose.position, fsd::worlds::degToRad(pose.yaw_deg)};
    const fsd::render::Frame frame = renderer.render(camera, p, want_depth);
    fsd::render::writePng(out, frame.rgb);
    if (!depth.empty()) {
      fsd::render::writePng(depth, fsd::render::colorizeDepth(frame.depth, cc.max_range));
    }
    if (!depth_mm.empty()) {
      fsd::render::writePng(depth_mm, fsd::render::depthToMillimetres(frame.depth));
    }
    outputs.commit();
  });
}

}  // namespace

FSDVLN_COMMAND("world", 40, setupWorldRender);
