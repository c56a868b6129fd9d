// Test double of libfranka's franka/active_control.h.
#pragma once
#include <franka/active_control_base.h>
#include <franka/exception.h>
