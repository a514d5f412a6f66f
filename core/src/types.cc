#include "d2delta/core/types.h"

namespace d2delta::core {

const char* ToString(AssemblyMode mode) {
  return mode == AssemblyMode::kDown ? "down" : "up";
}

const char* ToString(ElbowMode mode) {
  return mode == ElbowMode::kOut ? "out" : "in";
}

}  // namespace d2delta::core
