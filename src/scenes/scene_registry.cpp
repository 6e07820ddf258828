// The table of scenes: name -> factory. Adding a scene is one line here.
#include <cstring>

#include "sphark/scene.hpp"

namespace sphark {

std::unique_ptr<Scene> MakeSod1D();
std::unique_ptr<Scene> MakeSod3D();
std::unique_ptr<Scene> MakeSoundWave1D();
std::unique_ptr<Scene> MakeSoundWave2D();
std::unique_ptr<Scene> MakeSoundWave3D();
std::unique_ptr<Scene> MakeGresho();
std::unique_ptr<Scene> MakeNoh1D();
std::unique_ptr<Scene> MakeNoh2D();
std::unique_ptr<Scene> MakeNoh3D();
std::unique_ptr<Scene> MakeSedov2D();
std::unique_ptr<Scene> MakeSedov3D();
std::unique_ptr<Scene> MakeKelvinHelmholtz2D();
std::unique_ptr<Scene> MakeLecoanetKh();
std::unique_ptr<Scene> MakeSquare2D();
std::unique_ptr<Scene> MakeDiffusion1D();
std::unique_ptr<Scene> MakeDiffusion2D();
std::unique_ptr<Scene> MakeShearWave2D();
std::unique_ptr<Scene> MakeCooling();
std::unique_ptr<Scene> MakeBlob2D();
std::unique_ptr<Scene> MakeBlob3D();

namespace {
struct SceneEntry {
  const char *name;
  std::unique_ptr<Scene> (*make)();
};
const SceneEntry kScenes[] = {
    {"sod1d", MakeSod1D},
    {"sod3d", MakeSod3D},
    {"sedov2d", MakeSedov2D},
    {"sedov3d", MakeSedov3D},
    {"kh2d", MakeKelvinHelmholtz2D},
    {"kh_lecoanet", MakeLecoanetKh},
    {"square2d", MakeSquare2D},
    {"soundwave1d", MakeSoundWave1D},
    {"soundwave2d", MakeSoundWave2D},
    {"soundwave3d", MakeSoundWave3D},
    {"gresho", MakeGresho},
    {"noh1d", MakeNoh1D},
    {"noh2d", MakeNoh2D},
    {"noh3d", MakeNoh3D},
    {"diffusion1d", MakeDiffusion1D},
    {"diffusion2d", MakeDiffusion2D},
    {"shearwave2d", MakeShearWave2D},
    {"cooling", MakeCooling},
    {"blob2d", MakeBlob2D},
    {"blob3d", MakeBlob3D},
};
}  // namespace

std::string SceneNames() {
  std::string s;
  for (const SceneEntry &e : kScenes) s += (s.empty() ? "" : ", ") + std::string(e.name);
  return s;
}

PetscErrorCode SceneCreate(const char *name, std::unique_ptr<Scene> *scene) {
  PetscFunctionBeginUser;
  for (const SceneEntry &e : kScenes)
    if (std::strcmp(name, e.name) == 0) {
      *scene = e.make();
      PetscFunctionReturn(0);
    }
  SETERRQ(PETSC_COMM_WORLD, PETSC_ERR_ARG_UNKNOWN_TYPE, "Unknown scene '%s'; known scenes: %s",
          name, SceneNames().c_str());
}

}  // namespace sphark
