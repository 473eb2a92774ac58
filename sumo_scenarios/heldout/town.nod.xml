<?xml version="1.0" encoding="UTF-8"?>
<!-- Held-out town grid (never used in training): 3 x 3 junctions J<col><row> on a 150 m grid (x, y in 0..300 m),
     and 12 entry/exit arms of 120 m to fringe nodes W<row>, E<row> (west, east) and S<col>, N<col> (south, north).
     The four corner junctions are right-before-left (residential), the others priority junctions. -->
<nodes>
    <node id="J00" x="0.00" y="0.00" type="right_before_left"/>
    <node id="J01" x="0.00" y="150.00" type="priority"/>
    <node id="J02" x="0.00" y="300.00" type="right_before_left"/>
    <node id="J10" x="150.00" y="0.00" type="priority"/>
    <node id="J11" x="150.00" y="150.00" type="priority"/>
    <node id="J12" x="150.00" y="300.00" type="priority"/>
    <node id="J20" x="300.00" y="0.00" type="right_before_left"/>
    <node id="J21" x="300.00" y="150.00" type="priority"/>
    <node id="J22" x="300.00" y="300.00" type="right_before_left"/>
    <node id="W0" x="-120.00" y="0.00" type="priority"/>
    <node id="E0" x="420.00" y="0.00" type="priority"/>
    <node id="S0" x="0.00" y="-120.00" type="priority"/>
    <node id="N0" x="0.00" y="420.00" type="priority"/>
    <node id="W1" x="-120.00" y="150.00" type="priority"/>
    <node id="E1" x="420.00" y="150.00" type="priority"/>
    <node id="S1" x="150.00" y="-120.00" type="priority"/>
    <node id="N1" x="150.00" y="420.00" type="priority"/>
    <node id="W2" x="-120.00" y="300.00" type="priority"/>
    <node id="E2" x="420.00" y="300.00" type="priority"/>
    <node id="S2" x="300.00" y="-120.00" type="priority"/>
    <node id="N2" x="300.00" y="420.00" type="priority"/>
</nodes>
