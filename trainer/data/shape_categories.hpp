#pragma once
// The generators of the 13 categories. Each builds one object into the builder, in units where
// its longest side is about 1, y up, standing on y = 0 or above, its front towards +z.
#include "shape_builder.hpp"

namespace nvs::data {

// shape_seating.cpp
void build_bench(ShapeBuilder& b);
void build_chair(ShapeBuilder& b);
void build_sofa(ShapeBuilder& b);
// shape_furniture.cpp
void build_cabinet(ShapeBuilder& b);
void build_lamp(ShapeBuilder& b);
void build_table(ShapeBuilder& b);
// shape_vehicles.cpp
void build_airplane(ShapeBuilder& b);
void build_car(ShapeBuilder& b);
// shape_watercraft.cpp
void build_watercraft(ShapeBuilder& b);
// shape_devices.cpp
void build_display(ShapeBuilder& b);
void build_rifle(ShapeBuilder& b);
void build_speaker(ShapeBuilder& b);
void build_telephone(ShapeBuilder& b);

}  // namespace nvs::data
