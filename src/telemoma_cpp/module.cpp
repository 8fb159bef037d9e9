// Python bindings of the kinematics core (filled in by the kinematics work).
#include <pybind11/pybind11.h>

PYBIND11_MODULE(_kinematics, m) { m.doc() = "TeleMoMa C++ kinematics core"; }
