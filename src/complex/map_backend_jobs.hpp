#pragma once
// Every job of MapBackend: for the two translation units that instantiate it
// (map_backend_2.cpp, map_backend_3.cpp) and no other.
#include "complex/map_build.hpp"
#include "complex/map_edit.hpp"
#include "complex/map_ids.hpp"
#include "complex/map_sew.hpp"
#include "complex/map_snapshot.hpp"
