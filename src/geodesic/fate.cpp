#include "geodesic/fate.h"

namespace bendray {

const char* toString(Fate f) {
  switch (f) {
    case Fate::Escaped: return "escaped";
    case Fate::Captured: return "captured";
    case Fate::Hit: return "hit";
    case Fate::BudgetExhausted: return "budget_exhausted";
    case Fate::NumericalFailure: return "numerical_failure";
  }
  return "unknown";
}

}  // namespace bendray
