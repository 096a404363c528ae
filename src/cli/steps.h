// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The steps of the chain, private to the command: for each command of the table
// (commands.cpp), the function that checks and pre-parses it before any work (plan.cpp) and the
// one that runs it once per frame (run.cpp).
#include "cli.h"

#include <initializer_list>
#include <string>

namespace idmatte::cli {

/// A 0/1 modifier (also true/false, on/off); `fallback` when absent. Usage error otherwise.
int flag_modifier(const Step& step, const char* name, int fallback);
/// A modifier that is one of `allowed` words; `fallback` when absent. Usage error otherwise.
std::string word_modifier(const Step& step, const char* name, const char* fallback,
                          std::initializer_list<const char*> allowed);
/// --info:tree-depth=N, the levels of the names tree (N >= 1); -1 (all) when absent.
int tree_depth_modifier(const Step& step);
/// An argument as messages show it: in single quotes.
std::string quoted_arg(const std::string& text);

/// The error of a --layer given with a --graph, which names its layers in its nodes.
Error layer_with_graph(const Step& graph);

void plan_input(PlanState& ps, Step& step);
void plan_info(PlanState& ps, Step& step);
void plan_layer(PlanState& ps, Step& step);
void plan_matte(PlanState& ps, Step& step);
void plan_matte_file(PlanState& ps, Step& step);
void plan_invert(PlanState& ps, Step& step);
void plan_premult(PlanState& ps, Step& step);
void plan_keyable(PlanState& ps, Step& step);
void plan_preview(PlanState& ps, Step& step);
void plan_pick(PlanState& ps, Step& step);
void plan_decrypt(PlanState& ps, Step& step);
void plan_render(PlanState& ps, Step& step);
void plan_default_type(PlanState& ps, Step& step);
void plan_output(PlanState& ps, Step& step);

void run_input(FrameState& st, const Step& step);
void run_info(FrameState& st, const Step& step);
void run_layer(FrameState& st, const Step& step);
/// --matte and --matte-file: the matte of the step's entries.
void run_matte(FrameState& st, const Step& step);
void run_invert(FrameState& st, const Step& step);
void run_premult(FrameState& st, const Step& step);
void run_keyable(FrameState& st, const Step& step);
void run_preview(FrameState& st, const Step& step);
void run_pick(FrameState& st, const Step& step);
void run_decrypt(FrameState& st, const Step& step);
void run_render(FrameState& st, const Step& step);
void run_output(FrameState& st, const Step& step);

// Authoring (author.cpp): results of kind Layers.
void plan_cryptomerge(PlanState& ps, Step& step);
void run_cryptomerge(FrameState& st, const Step& step);
void plan_encrypt(PlanState& ps, Step& step);
void run_encrypt(FrameState& st, const Step& step);
void plan_crypto_pack(PlanState& ps, Step& step);
void run_crypto_pack(FrameState& st, const Step& step);

}  // namespace idmatte::cli
