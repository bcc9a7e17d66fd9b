#pragma once
// Everything in one include.
#include "topocoll/complex/builders.hpp"
#include "topocoll/complex/complex.hpp"
#include "topocoll/complex/fibers.hpp"
#include "topocoll/complex/topology.hpp"
#include "topocoll/core/error.hpp"
#include "topocoll/io/state.hpp"
#include "topocoll/io/time_series.hpp"
#include "topocoll/values/values.hpp"
#include "topocoll/view/view.hpp"
