// SPDX-License-Identifier: Apache-2.0
// Kept fields a VRML/X3D output cannot carry (H-Anim's in VRML97, a joints list of USEs
// the XML converter cannot place): one one-line warning per node type, naming the fields
// by name, counting the nodes and placing the first; never the raw source text.
#include "io/x3d/vrml_test_helpers.h"

using namespace vrmltest;

namespace {

constexpr std::string_view kHumanoid = R"(#X3D V3.3 utf8
PROFILE Immersive
COMPONENT H-Anim:1
DEF Hum HAnimHumanoid {
  name "hum"
  skeleton [
    DEF J1 HAnimJoint {
      name "j1" skinCoordIndex [ 0 1 ] skinCoordWeight [ 1 1 ]
      children [
        DEF J2 HAnimJoint { name "j2" skinCoordIndex [ 2 ] skinCoordWeight [ 1 ] }
        DEF J3 HAnimJoint { name "j3" center 0 1 0 }
      ]
    }
  ]
  joints [ USE J1 USE J2 USE J3 ]
}
)";

std::vector<Diagnostic> mentioning(const Diagnostics& all, std::string_view what) {
    std::vector<Diagnostic> out;
    for (const Diagnostic& d : all)
        if (d.message.find(what) != std::string::npos) out.push_back(d);
    return out;
}

}  // namespace

TEST(VrmlWriterLostFields, OneWarningPerNodeTypeNamingFieldsCountAndFirstPlace) {
    const Decoded in = parsed(kHumanoid, "hum.x3dv");
    Diagnostics d;
    const auto text = encode(in.scene, Format::Vrml, &d);
    ASSERT_TRUE(text) << text.error().to_string();
    const auto joints = mentioning(d, "HAnimJoint");
    ASSERT_EQ(joints.size(), 1u) << "one warning for the three joints";
    EXPECT_EQ(joints[0].kind, Diagnostic::Kind::Loss);
    EXPECT_EQ(joints[0].message,
              "3 HAnimJoint nodes: fields name, skinCoordIndex, skinCoordWeight cannot be "
              "written as vrml; dropped (the first here)");
    EXPECT_EQ(joints[0].where.line, 8u);  // J1's first kept field
    EXPECT_EQ(joints[0].where.column, 7u);
    const auto humanoid = mentioning(d, "HAnimHumanoid");
    ASSERT_EQ(humanoid.size(), 1u);
    EXPECT_EQ(humanoid[0].message,
              "HAnimHumanoid Hum: fields name, joints cannot be written as vrml; dropped");
    EXPECT_EQ(humanoid[0].where.line, 5u);
}

TEST(VrmlWriterLostFields, WarningIsOneLineWithoutSourceText) {
    const Decoded in = parsed(kHumanoid, "hum.x3dv");
    for (const Format f : {Format::Vrml, Format::X3d}) {
        Diagnostics d;
        const auto text = encode(in.scene, f, &d);
        ASSERT_TRUE(text) << text.error().to_string();
        for (const Diagnostic& x : d) {
            EXPECT_EQ(x.message.find('\n'), std::string::npos) << x.message;
            EXPECT_EQ(x.message.find("USE "), std::string::npos) << x.message;
            EXPECT_EQ(x.message.find('['), std::string::npos) << x.message;
        }
    }
}

TEST(VrmlWriterLostFields, XmlSourceFieldsAreNamedByAttribute) {
    const std::string xml = R"(<?xml version="1.0" encoding="UTF-8"?>
<X3D profile='Immersive' version='3.3'>
<head><component name='H-Anim' level='1'/></head>
<Scene>
<HAnimHumanoid DEF='Hum' name='hum'>
  <HAnimJoint DEF='J1' containerField='skeleton' name='j1' skinCoordIndex='0 1' skinCoordWeight='1 1'/>
  <HAnimJoint DEF='J2' containerField='skeleton' name='j2' llimit='0 0 0'/>
</HAnimHumanoid>
</Scene>
</X3D>
)";
    const Decoded in = parsed(xml, "hum.x3d");
    Diagnostics d;
    const auto text = encode(in.scene, Format::Vrml, &d);
    ASSERT_TRUE(text) << text.error().to_string();
    const auto joints = mentioning(d, "HAnimJoint");
    ASSERT_EQ(joints.size(), 1u);
    EXPECT_EQ(joints[0].message,
              "2 HAnimJoint nodes: fields name, skinCoordIndex, skinCoordWeight, llimit cannot "
              "be written as vrml; dropped (the first here)");
    EXPECT_EQ(joints[0].where.line, 6u);
}
