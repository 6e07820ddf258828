// integrators/integrator_history.cpp — an integrator's history between steps, for checkpoints
// (see GetIntegratorHistory in include/sphark/integrators.hpp). The TS types that keep one
// compose the two functions on the TS; for the others the history is empty.
#include "integrators/sundials_common.hpp"

namespace sphark {

PetscErrorCode GetIntegratorHistory(TS ts, std::vector<double> *history) {
  PetscErrorCode (*get)(TS, std::vector<double> *) = nullptr;

  PetscFunctionBegin;
  PetscValidHeaderSpecific(ts, TS_CLASSID, 1);
  history->clear();
  PetscCall(PetscObjectQueryFunction((PetscObject)ts, internal::kGetHistoryName, &get));
  if (get) PetscCall((*get)(ts, history));
  PetscFunctionReturn(0);
}

PetscErrorCode SetIntegratorHistory(TS ts, const std::vector<double> &history) {
  PetscErrorCode (*set)(TS, const std::vector<double> &) = nullptr;

  PetscFunctionBegin;
  PetscValidHeaderSpecific(ts, TS_CLASSID, 1);
  if (history.empty()) PetscFunctionReturn(0);
  PetscCall(PetscObjectQueryFunction((PetscObject)ts, internal::kSetHistoryName, &set));
  PetscCheck(set, PetscObjectComm((PetscObject)ts), PETSC_ERR_ARG_INCOMP,
             "The checkpoint holds an integrator history (%zu values) that this TS type does not "
             "keep: resume with the -ts_type the checkpoint was written with",
             history.size());
  PetscCall((*set)(ts, history));
  PetscFunctionReturn(0);
}

}  // namespace sphark
