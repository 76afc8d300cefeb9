#pragma once
/// @file
/// Umbrella header: everything in flexarm's public C++ API.

#include "flexarm/config.hpp"
#include "flexarm/control/delay_line.hpp"
#include "flexarm/control/delayed_feedback.hpp"
#include "flexarm/control/pd_controller.hpp"
#include "flexarm/control/state_feedback.hpp"
#include "flexarm/core/error.hpp"
#include "flexarm/model/amm_model.hpp"
#include "flexarm/model/beam.hpp"
#include "flexarm/model/mode_shapes.hpp"
#include "flexarm/sim/rk4.hpp"
#include "flexarm/sim/simulate.hpp"
