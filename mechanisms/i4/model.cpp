// The one instantiation of KernelModel<I4Kernel> for the programs that link pmcal::kernel_i4.
#include "i4_kernel.hpp"

template class pmcal::KernelModel<pmcal::i4::I4Kernel>;
