#include "broken_kernels.hpp"
#include "pmcal/core/plugin.hpp"

PMCAL_MECHANISM_PLUGIN(pmcal::KernelModel<pmcal::testing::WrongJacobianKernel>, "wrong_jacobian",
                       "0.0.1", "the I4 with one wrong Jacobian entry (a test of pmcal check)")
