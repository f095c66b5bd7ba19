#include "engine/containers/orientation.h"

namespace probebake::engine {

// Each preset's map, derived in docs/orientation.md from the engine's world frame (which of its
// axes is right, up and forward: the probe's front, the lat-long centre -Z of ours, becomes the
// engine's forward) and its cube lookup rule.
SignedPermutation FileToCanonical(Orientation preset, MirrorAxis mirror) {
  SignedPermutation p;
  switch (preset) {
    case Orientation::kCanonical:
    case Orientation::kGodot:  // right-handed, +Y up, -Z forward, texture(cube, dir)
      break;
    case Orientation::kFilament:  // cmgen's default mirror: sampleAt(-x, y, z)
    case Orientation::kThreejs:   // flipEnvMap = -1: textureCube(envMap, (-x, y, z))
      p.sign = {-1, 1, 1};
      break;
    case Orientation::kUnity:  // left-handed, +Y up, +Z forward: ours = (x, y, -z)
      p.sign = {1, 1, -1};
      break;
    case Orientation::kUnreal:  // left-handed, +Z up, +X forward, +Y right: ours = (y, z, -x)
      p.axis = {1, 2, 0};
      p.sign = {1, 1, -1};
      break;
  }
  if (mirror == MirrorAxis::kNone) return p;
  // T(g) = P(M g): M negates component m of g, which P reads into the slot whose axis is m.
  const int m = mirror == MirrorAxis::kX ? 0 : mirror == MirrorAxis::kY ? 1 : 2;
  for (int k = 0; k < 3; ++k)
    if (p.axis[k] == m) p.sign[k] = -p.sign[k];
  return p;
}

CubeMap OrientCube(const CubeMap& cube, const SignedPermutation& t) {
  if (t.IsIdentity()) return cube;
  // A signed permutation maps every texel centre onto another texel centre exactly.
  return GatherNearestTexels(cube, cube.size, [&t](const glm::dvec3& d) { return t(d); });
}

const char* OrientationDescription(Orientation preset) {
  switch (preset) {
    case Orientation::kCanonical:
      return "CONVENTIONS.md cube (GL / D3D / KTX face convention, right-handed, +Y up)";
    case Orientation::kFilament:
      return "Filament / cmgen: cmgen's default horizontal mirror, texel of file direction g "
             "holds our (-g.x, g.y, g.z)";
    case Orientation::kGodot:
      return "Godot: right-handed, +Y up, -Z forward, texture(cube, dir): the canonical cube";
    case Orientation::kThreejs:
      return "three.js: CubeTexture sampled at (-x, y, z) (flipEnvMap -1): texel of file "
             "direction g holds our (-g.x, g.y, g.z)";
    case Orientation::kUnity:
      return "Unity: left-handed, +Y up, +Z forward, D3D cube lookup: texel of file direction g "
             "holds our (g.x, g.y, -g.z)";
    case Orientation::kUnreal:
      return "Unreal: left-handed, +Z up, +X forward, +Y right, D3D cube lookup: texel of file "
             "direction g holds our (g.y, g.z, -g.x)";
  }
  return "?";
}

}  // namespace probebake::engine
