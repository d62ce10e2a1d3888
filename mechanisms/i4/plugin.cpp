#include "i4_kernel.hpp"
#include "pmcal/core/plugin.hpp"

template class pmcal::KernelModel<pmcal::i4::I4Kernel>;

PMCAL_MECHANISM_PLUGIN(pmcal::i4::I4Model, "i4", "1.0.0",
                       "I4 4-dof parallel mechanism (Krut et al. 2003), model of Renaud et al. 2004")
