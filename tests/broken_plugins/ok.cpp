// A good plugin, to check the loader's successful path next to the broken ones.
#include "i4_kernel.hpp"
#include "pmcal/core/plugin.hpp"

PMCAL_MECHANISM_PLUGIN(pmcal::i4::I4Model, "ok", "0.0.1", "the I4 model under another name")
