// Catch2 for pmcal tests. Include it after every other header: Ceres pulls in
// glog, whose CHECK macro would otherwise silently replace Catch's.
#pragma once

#include <catch2/catch.hpp>

#undef CHECK
#define CHECK(...) INTERNAL_CATCH_TEST("CHECK", Catch::ResultDisposition::ContinueOnFailure, __VA_ARGS__)
