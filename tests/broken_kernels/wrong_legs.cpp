#include "broken_kernels.hpp"
#include "pmcal/core/plugin.hpp"

PMCAL_MECHANISM_PLUGIN(pmcal::KernelModel<pmcal::testing::WrongLegsKernel>, "wrong_legs", "0.0.1",
                       "the I4 with rods that disagree with the IKM (a test of pmcal check)")
