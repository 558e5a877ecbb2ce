# A lane marking or road edge as a polyline in the scene's frame.

uint8 TYPE_UNKNOWN=0
uint8 TYPE_SOLID=1
uint8 TYPE_DASHED=2
uint8 TYPE_ROAD_EDGE=3

# Painted line type, one of TYPE_*.
uint8 type

# Points of the polyline in the scene's frame, m, ordered along the direction of travel.
Point2[] points
