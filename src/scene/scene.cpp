#include "scene/scene.h"

namespace bendray {

const char* toString(ModelKind m) {
  switch (m) {
    case ModelKind::Flat: return "flat";
    case ModelKind::Newtonian: return "newtonian";
    case ModelKind::Schwarzschild: return "schwarzschild";
    case ModelKind::Kerr: return "kerr";
    case ModelKind::Auto: return "auto";
  }
  return "unknown";
}

const char* toString(IntegratorKind k) {
  switch (k) {
    case IntegratorKind::Euler: return "euler";
    case IntegratorKind::Rk4: return "rk4";
    case IntegratorKind::Gl4: return "gl4";
    case IntegratorKind::Dopri5: return "dopri5";
  }
  return "unknown";
}

}  // namespace bendray
