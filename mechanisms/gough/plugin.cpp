#include "gough_kernel.hpp"
#include "pmcal/core/plugin.hpp"

template class pmcal::KernelModel<pmcal::gough::GoughKernel>;

PMCAL_MECHANISM_PLUGIN(pmcal::gough::GoughModel, "gough", "1.0.0",
                       "6-6 Gough-Stewart platform with prismatic legs")
