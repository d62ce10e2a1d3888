// The one instantiation of KernelModel<H4Kernel> for the programs that link pmcal::kernel_h4.
#include "h4_kernel.hpp"

template class pmcal::KernelModel<pmcal::h4::H4Kernel>;
