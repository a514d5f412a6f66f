#ifndef D2DELTA_CORE_SRC_ANGLES_H_
#define D2DELTA_CORE_SRC_ANGLES_H_

// Internal: angle constants shared by the core's sources (one definition, so
// that sources compiled together, as in a unity build, agree).

namespace d2delta::core::internal {

inline constexpr double kTwoPi = 6.283185307179586;

}  // namespace d2delta::core::internal

#endif  // D2DELTA_CORE_SRC_ANGLES_H_
