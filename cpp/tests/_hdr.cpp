#include <gtest/gtest.h>
#include "robots.hpp"
#include "smoothstack/dynamics.hpp"
#include "smoothstack/stack.hpp"
#include "smoothstack/errors.hpp"
#include "pinocchio_reference.hpp"
#include "smoothstack/tasks/contact_task.hpp"
#include "smoothstack/tasks/frame_task.hpp"
