#include "tcal/number.hpp"


namespace tcal {
const char* describe(NumberStatus status) {
  switch (status) {
    case NumberStatus::ok:
      return "is a number";
    case NumberStatus::empty:
      return "is empty";
    case NumberStatus::not_a_number:
      return "is not a number";
    case NumberStatus::out_of_range:
      return "is out of range";
    case NumberStatus::not_finite:
      return "is not finite";
  }
  return "is not a number";
}

}  // namespace tcal
