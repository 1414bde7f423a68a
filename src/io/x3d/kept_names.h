// SPDX-License-Identifier: Apache-2.0
// The DEF names of one VRML/X3D output and the kept (passthrough) text written into it:
// every DEF unique in its scope, the USEs, ROUTEs, IMPORTs and EXPORTs of kept text
// following the node they meant under the name the output gave it, and no ROUTE naming a
// node the output does not define. A PROTO body (classic PROTO, XML ProtoDeclare) is its
// own scope: its DEFs are seen only inside it, and its names are unique only there.
#pragma once

#include <cstddef>
#include <map>
#include <set>
#include <string>
#include <string_view>
#include <vector>

namespace meshpost::detail {

/// The names of the output's top scope, as the writer goes.
struct OutputNames {
    /// Names no new DEF may take: every DEF of kept text anywhere in the scene (noted before
    /// writing) and every name written so far.
    std::set<std::string, std::less<>> reserved;
    /// Names DEF'd (or IMPORTed AS) in the output so far, at the top scope.
    std::set<std::string, std::less<>> defined;
    /// Input DEF name -> the name the output wrote for the latest node of that name.
    std::map<std::string, std::string, std::less<>> current;

    /// The output name of a node the input calls `input` ("input" itself if not renamed).
    std::string output_name(std::string_view input) const;
    /// `base_2`, `base_3`, ... : the first not reserved; reserves it.
    std::string fresh(std::string_view base);
};

/// Kept text, rewritten for the output.
struct KeptText {
    std::string text;
    /// Top-scope ROUTEs cut out of `text` because a node they name is not (yet) defined in
    /// the output, as they were written (input names): retried at the end of the output.
    std::vector<std::string> unresolved;
    /// ROUTEs inside PROTO bodies that name no DEF of their body: cut, dropped.
    std::vector<std::string> dropped;  ///< as "ROUTE a.f TO b.g"
};

/// Rewrites kept text written in the output's syntax (`xml`: X3D XML elements, else
/// VRML97 / X3D classic statements) at the top scope: a DEF whose name the output already
/// defines gets a fresh one (`names.fresh`), and every DEF defines its name in `names`; a
/// USE, a ROUTE's nodes, an IMPORT's Inline and an EXPORT's node take the output's name
/// for them; IMPORT ... AS defines its name. Inside a PROTO body the same is done in the
/// body's own scope. A ROUTE naming a node its scope does not define is cut out (see
/// KeptText). Text that does not tokenize is returned unchanged.
KeptText rewrite_kept_names(std::string_view text, bool xml, OutputNames& names);

/// Notes every DEF name of kept text (any scope, either syntax) in `into`.
void note_kept_defs(std::string_view text, std::set<std::string, std::less<>>& into);

/// "ROUTE a.f TO b.g" for a ROUTE statement or element ("" if `text` is none).
std::string describe_route(std::string_view text, bool xml);

}  // namespace meshpost::detail
