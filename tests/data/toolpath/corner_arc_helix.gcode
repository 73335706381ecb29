; Hand-made check program (tests/core/toolpath_check.mjs): lines, sharp corners, tangent
; G2/G3 arcs and a helix, in the travel of seed_printer_machine.json. Written by hand.
G21 ; mm
G90 ; absolute
G0 X20 Y20 Z1 ; rapid from home
G1 X60 Y20 F3000 ; line
G1 X60 Y60 ; 90 degree corner at (60, 20)
G1 X40 Y60 ; 90 degree corner at (60, 60)
G3 X20 Y40 I0 J-20 ; quarter arc, centre (40, 40), tangent to the line before
G1 X20 Y30 ; tangent line
G3 X30 Y20 I10 J0 ; quarter arc, centre (30, 30), tangent at both ends
G1 X80 Y20 ; tangent line
G3 X80 Y20 Z5 I0 J20 F1200 ; helix: one full turn about (80, 40), r 20, rising 4 mm
G1 X120 Y20 Z5 ; line out of the helix
G1 X120 Y80 F3000 ; 90 degree corner at (120, 20)
G1 X121 Y40 ; acute corner (about 1.4 degrees) at (120, 80)
G2 X141 Y40 I10 J0 ; half circle clockwise, centre (131, 40), entered at a corner
G1 X141 Y10 ; tangent line
