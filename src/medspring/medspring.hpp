#pragma once
/// @file medspring.hpp
/// @brief Everything a program embedding medspring usually needs: Tissue (a model stepped with
/// tools, in mm and N), the real-time loop for devices, the model files and the jobs on files.
/// The stage headers under medspring/ offer the rest.

#include "medspring/api/tissue.hpp"
#include "medspring/core/error.hpp"
#include "medspring/core/version.hpp"
#include "medspring/model/model_io.hpp"
#include "medspring/pipeline/jobs.hpp"
#include "medspring/realtime/realtime_loop.hpp"
