#include "gough_kernel.hpp"
#include "pmcal/core/plugin.hpp"

PMCAL_MECHANISM_PLUGIN(pmcal::gough::GoughModel, "gough", "1.0.0",
                       "6-6 Gough-Stewart platform with prismatic legs")
