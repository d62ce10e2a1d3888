// The one instantiation of KernelModel<GoughKernel> for the programs that link pmcal::kernel_gough.
#include "gough_kernel.hpp"

template class pmcal::KernelModel<pmcal::gough::GoughKernel>;
