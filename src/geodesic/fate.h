// Ray fates (docs/conventions.md, "Ray fates"): every pixel has exactly one. The numbers
// are the EXR `fate` channel's and the GPU kernels' (BR_FATE_*).
#pragma once

namespace bendray {

enum class Fate : int {
  Escaped = 0,
  Captured = 1,
  Hit = 2,
  BudgetExhausted = 3,
  NumericalFailure = 4
};
inline constexpr int kFateCount = 5;
// "escaped", "captured", "hit", "budget_exhausted", "numerical_failure".
const char* toString(Fate);

}  // namespace bendray
