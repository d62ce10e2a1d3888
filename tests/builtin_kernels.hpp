// The built-in mechanisms, listed once: the typed tests run over BuiltinModels
// (TEMPLATE_LIST_TEST_CASE), the others over builtin_models().
#pragma once

#include <memory>
#include <tuple>
#include <vector>

#include "gough_kernel.hpp"
#include "h4_kernel.hpp"
#include "i4_kernel.hpp"

namespace pmcal::testing {

using BuiltinModels = std::tuple<i4::I4Model, gough::GoughModel, h4::H4Model>;

/// One model of each built-in mechanism, in BuiltinModels' order.
inline std::vector<std::shared_ptr<const MechanismModel>> builtin_models() {
  return std::apply(
      [](auto... model) {
        return std::vector<std::shared_ptr<const MechanismModel>>{
            std::make_shared<const decltype(model)>()...};
      },
      BuiltinModels{});
}

}  // namespace pmcal::testing
