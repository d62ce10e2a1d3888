#include "h4_kernel.hpp"
#include "pmcal/core/plugin.hpp"

template class pmcal::KernelModel<pmcal::h4::H4Kernel>;

PMCAL_MECHANISM_PLUGIN(pmcal::h4::H4Model, "h4", "1.0.0",
                       "H4 4-dof parallel mechanism with linear actuators (Pierrot and Company 1999)")
