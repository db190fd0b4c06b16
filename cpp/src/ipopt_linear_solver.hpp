#pragma once
// Internal to vgc_core (and its tests): the sparse LDL^T that solves Ipopt's linear systems.

#include <string>

namespace vgc::detail {

/// Ipopt's `linear_solver` value under which useLdlLinearSolver() installs vgc's solver.
inline const std::string kLdlLinearSolver = "ma27";

/// Makes Ipopt's MA27 interface call vgc's LDL^T (AMD ordering, no pivoting) instead of HSL's MA27,
/// through Ipopt's public hook for the HSL routines (LSL_setMA27). Idempotent and thread-safe.
///
/// Why: Debian's Ipopt solves with sequential MUMPS, whose fixed costs dominate the SQP's small QPs
/// and whose global state forbids concurrent solves. An LDL^T without pivoting is exact for the
/// quasi-definite systems of a convex QP (Ipopt's inertia correction makes any other one so), its
/// inertia is the signs of D, and it keeps its factors in Ipopt's arrays and its work arrays (and
/// its last analysis, reused while the pattern repeats) per thread, so solves run in parallel.
void useLdlLinearSolver();

}  // namespace vgc::detail
