// problem/problem_auto.cpp — -ts_type auto (include/sphark/integrator_choice.hpp): Problem::SetUpTS
// measures the spread of the stable steps at the initial state (from the CFL evaluation it makes
// anyway) and replaces "auto" by the chosen type before the caller's TSSetFromOptions. The
// choice and its reason are printed, and carried in the TS's name (the first line of -ts_view).
// An explicit -ts_type other than auto is never changed.
#include <petscts.h>

#include <cstring>
#include <string>
#include <vector>

#include "parallel/gather.hpp"
#include "problem/problem_impl.hpp"
#include "sphark/integrator_choice.hpp"

namespace sphark {

PetscErrorCode Problem::Impl::ChooseTSType(TS t, double *dt0) {
  PetscFunctionBeginUser;
  char type[64] = "", single[64] = "arkode";
  PetscBool given = PETSC_FALSE;
  PetscReal threshold = 16, cfl = ho.cfl;  // 16: between the blob's 10.5 and Noh's 24 (docs/multirate.md)
  PetscCall(PetscOptionsGetString(nullptr, nullptr, "-ts_type", type, sizeof(type), &given));
  PetscOptionsBegin(comm, nullptr, "Integrator choice of -ts_type auto (docs/multirate.md)", nullptr);
  PetscCall(PetscOptionsString("-ts_auto_single", "-ts_type auto: the single-rate TS type", nullptr,
                               single, single, sizeof(single), nullptr));
  PetscCall(PetscOptionsReal("-ts_auto_spread", "-ts_type auto: multirate (kdkbins) when max/min of the stable steps h/v_sig at the start exceeds this", nullptr,
                             threshold, &threshold, nullptr));
  PetscCall(PetscOptionsReal("-ts_auto_cfl", "-ts_type auto: -sph_cfl of the multirate choice (default: -sph_cfl)", nullptr,
                             cfl, &cfl, nullptr));
  PetscOptionsEnd();
  if (!given || std::strcmp(type, "auto") != 0) PetscFunctionReturn(0);
  PetscCheck(threshold >= 1, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-ts_auto_spread %g is below 1: give the factor of the stable steps' spread (1 or more) "
             "above which -ts_type auto picks multirate",
             (double)threshold);
  PetscCheck(cfl > 0, comm, PETSC_ERR_ARG_OUTOFRANGE, "-ts_auto_cfl %g must be positive", (double)cfl);
  PetscCheck(std::strcmp(single, "auto") != 0, comm, PETSC_ERR_ARG_WRONG,
             "-ts_auto_single auto: give a TS type (arkode, cvode, rk, ...)");

  // What kdkbins (F on an active subset, hydro_active.cpp; ts_kdkbins.cpp) cannot take.
  std::string cannot;
  if (implicit.active()) cannot = "implicit physics is on (kdkbins integrates the explicit hydrodynamics only)";
  else if (ho.scheme != Scheme::kClassic) cannot = "-sph_scheme iad (kdkbins needs F on an active subset: classic only)";
  StepSpread s;
  if (!dist) {
    s = StableStepSpread(hydro.last().h.data(), hydro.last().v_sig.data(), local_count());
  } else {  // every particle's h and v_sig in global order (O(N) once): the one-rank figures
    std::vector<double> hv(2 * (size_t)local_count());
    for (PetscInt i = 0; i < local_count(); ++i) hv[2 * (size_t)i] = dist->h(i), hv[2 * (size_t)i + 1] = dist->v_sig(i);
    PetscCall(GatherGlobalOrder(comm, gid, 2, &hv));
    const size_t n = hv.size() / 2;
    std::vector<double> h(n), v_sig(n);
    for (size_t a = 0; a < n; ++a) h[a] = hv[2 * a], v_sig[a] = hv[2 * a + 1];
    s = StableStepSpread(h.data(), v_sig.data(), (PetscInt)n);
  }
  const IntegratorChoice choice = ChooseIntegrator(s, threshold, cannot, single);
  if (choice.multirate && cfl != ho.cfl) {
    *dt0 *= cfl / ho.cfl;
    ho.cfl = cfl;
    hydro.SetCfl(cfl);
    if (dist) dist->SetCfl(cfl);
  }
  PetscCall(PetscOptionsSetValue(nullptr, "-ts_type", choice.type.c_str()));
  char line[512];
  PetscCall(PetscSNPrintf(line, sizeof(line), "%s at CFL %g, chosen by -ts_type auto: %s",
                          choice.type.c_str(), ho.cfl, choice.reason.c_str()));
  PetscCall(PetscObjectSetName((PetscObject)t, line));
  PetscCall(PetscPrintf(comm, "Integrator: %s\n", line));
  PetscFunctionReturn(0);
}

}  // namespace sphark
