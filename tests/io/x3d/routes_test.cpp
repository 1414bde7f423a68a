// SPDX-License-Identifier: Apache-2.0
// ROUTEs into the coordinates of refined shapes are named in a warning (issue 20).
#include "io/x3d/routes.h"

#include <gtest/gtest.h>

#include "vrml_test_helpers.h"

using namespace meshpost;
using namespace vrmltest;

namespace {

TEST(X3dRoutes, InterpolatorRoutedToARefinedCoordinateIsWarned) {
    // xj3d coordmorph_ifs.wrl: a CoordinateInterpolator morphs the IndexedFaceSet's points.
    const char* wrl =
        "#VRML V2.0 utf8\n"
        "Shape { geometry IndexedFaceSet { coord DEF C Coordinate { point [ 0 0 0, 1 0 0, 0 1 0 "
        "] } coordIndex [ 0 1 2 -1 ] } }\n"
        "DEF CI CoordinateInterpolator { key [ 0 1 ] keyValue [ 0 0 0, 1 0 0, 0 1 0, 0 0 0, 1 0 "
        "0, 0 2 0 ] }\n"
        "DEF TS TimeSensor { loop TRUE }\n"
        "ROUTE TS.fraction_changed TO CI.set_fraction\n"
        "ROUTE CI.value_changed TO C.set_point\n";
    const Decoded r = parsed(wrl, "morph.wrl");
    Diagnostics d;
    EXPECT_EQ(detail::warn_routes_into_changed_coordinates(r.scene, {true}, d), 1u);
    ASSERT_EQ(d.size(), 1u);
    EXPECT_NE(d[0].message.find("ROUTE CI.value_changed TO C.set_point"), std::string::npos);
    Diagnostics none;  // not refined (or the same vertices): nothing to say
    EXPECT_EQ(detail::warn_routes_into_changed_coordinates(r.scene, {false}, none), 0u);
    // The same in X3D XML.
    const Decoded x = parsed(
        "<X3D profile='Immersive' version='3.3'><Scene><Shape><IndexedFaceSet coordIndex='0 1 2 "
        "-1'><Coordinate DEF='C' point='0 0 0 1 0 0 0 1 0'/></IndexedFaceSet></Shape>"
        "<CoordinateInterpolator DEF='CI' key='0 1' keyValue='0 0 0 1 0 0 0 1 0 0 0 0 1 0 0 0 2 "
        "0'/><ROUTE fromNode='CI' fromField='value_changed' toNode='C' toField='point'/>"
        "</Scene></X3D>",
        "morph.x3d");
    Diagnostics dx;
    EXPECT_EQ(detail::warn_routes_into_changed_coordinates(x.scene, {true}, dx), 1u);
}

TEST(X3dRoutes, InterpolatorRoutedToARefinedNormalIsWarned) {
    // x3d-resources NormalInterpolatorExample.x3d: the Normal is DEF'd in the face set.
    const Decoded r = parsed(
        "<X3D profile='Immersive' version='3.3'><Scene><Shape><IndexedFaceSet coordIndex='0 1 2 "
        "-1'><Coordinate point='0 0 0 1 0 0 0 1 0'/><Normal DEF='N' vector='0 0 1 0 0 1 0 0 1'/>"
        "</IndexedFaceSet></Shape><NormalInterpolator DEF='NI' key='0 1' keyValue='0 0 1 0 0 1 "
        "0 0 1 0 1 0 0 1 0 0 1 0'/><ROUTE fromNode='NI' fromField='value_changed' toNode='N' "
        "toField='set_vector'/></Scene></X3D>",
        "normal.x3d");
    Diagnostics d;
    EXPECT_EQ(detail::warn_routes_into_changed_coordinates(r.scene, {true}, d), 1u);
    ASSERT_EQ(d.size(), 1u);
    EXPECT_NE(d[0].message.find("vectors of a refined Normal"), std::string::npos);
    Diagnostics none;
    EXPECT_EQ(detail::warn_routes_into_changed_coordinates(r.scene, {false}, none), 0u);
}

}  // namespace
