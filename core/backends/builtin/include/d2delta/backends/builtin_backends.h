#ifndef D2DELTA_BACKENDS_BUILTIN_BACKENDS_H_
#define D2DELTA_BACKENDS_BUILTIN_BACKENDS_H_

/// @file
/// The backends d2deltad ships with. A new backend is its own library with
/// a registration function, plus one line in builtin_backends.cc (and one
/// in its CMakeLists): nothing in the server changes.

#include "d2delta/core/backend_registry.h"

namespace d2delta::backends {

/// Registers "sim" (default) and "modbus".
void RegisterBuiltinBackends(core::BackendRegistry* registry);

}  // namespace d2delta::backends

#endif  // D2DELTA_BACKENDS_BUILTIN_BACKENDS_H_
