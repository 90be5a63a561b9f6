// Placeholder binding; the exact planner lands with the native-planner issue.
#include <nanobind/nanobind.h>
namespace nb = nanobind;
NB_MODULE(_native, m) {
  m.def("abi_version", []() { return 0; }, "Version of the native planner's Python ABI.");
}
