#pragma once
// The model catalogue: ready-made transformations and patches built on `rewrite`.
#include "topocoll/models/patches.hpp"
#include "topocoll/models/subdivision.hpp"
#include "topocoll/models/transformations.hpp"
