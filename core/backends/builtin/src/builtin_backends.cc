#include "d2delta/backends/builtin_backends.h"

#include "d2delta/modbus/modbus_registration.h"
#include "d2delta/sim/sim_registration.h"

namespace d2delta::backends {

void RegisterBuiltinBackends(core::BackendRegistry* registry) {
  // On an empty registry the names cannot be taken.
  (void)sim::RegisterSimBackend(registry);
  (void)modbus::RegisterModbusBackend(registry);
}

}  // namespace d2delta::backends
