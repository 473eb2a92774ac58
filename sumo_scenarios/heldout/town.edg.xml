<?xml version="1.0" encoding="UTF-8"?>
<!-- Held-out town grid edges: J<a>_J<b> between junctions, in_X / out_X on the arm to fringe node X. Row 1 (y = 150)
     is a 2+2-lane avenue (50 km/h, priority 3), column 1 (x = 150) a 2+2-lane main street (40 km/h, priority 2); the
     other streets are 1+1-lane residential streets (40 km/h, priority 1). -->
<edges>
    <!-- east-west streets (row 1 is the 2+2-lane avenue) -->
    <edge id="in_W0" from="W0" to="J00" priority="1" numLanes="1" speed="11.11"/>
    <edge id="out_W0" from="J00" to="W0" priority="1" numLanes="1" speed="11.11"/>
    <edge id="J00_J10" from="J00" to="J10" priority="1" numLanes="1" speed="11.11"/>
    <edge id="J10_J00" from="J10" to="J00" priority="1" numLanes="1" speed="11.11"/>
    <edge id="J10_J20" from="J10" to="J20" priority="1" numLanes="1" speed="11.11"/>
    <edge id="J20_J10" from="J20" to="J10" priority="1" numLanes="1" speed="11.11"/>
    <edge id="in_E0" from="E0" to="J20" priority="1" numLanes="1" speed="11.11"/>
    <edge id="out_E0" from="J20" to="E0" priority="1" numLanes="1" speed="11.11"/>
    <edge id="in_W1" from="W1" to="J01" priority="3" numLanes="2" speed="13.89"/>
    <edge id="out_W1" from="J01" to="W1" priority="3" numLanes="2" speed="13.89"/>
    <edge id="J01_J11" from="J01" to="J11" priority="3" numLanes="2" speed="13.89"/>
    <edge id="J11_J01" from="J11" to="J01" priority="3" numLanes="2" speed="13.89"/>
    <edge id="J11_J21" from="J11" to="J21" priority="3" numLanes="2" speed="13.89"/>
    <edge id="J21_J11" from="J21" to="J11" priority="3" numLanes="2" speed="13.89"/>
    <edge id="in_E1" from="E1" to="J21" priority="3" numLanes="2" speed="13.89"/>
    <edge id="out_E1" from="J21" to="E1" priority="3" numLanes="2" speed="13.89"/>
    <edge id="in_W2" from="W2" to="J02" priority="1" numLanes="1" speed="11.11"/>
    <edge id="out_W2" from="J02" to="W2" priority="1" numLanes="1" speed="11.11"/>
    <edge id="J02_J12" from="J02" to="J12" priority="1" numLanes="1" speed="11.11"/>
    <edge id="J12_J02" from="J12" to="J02" priority="1" numLanes="1" speed="11.11"/>
    <edge id="J12_J22" from="J12" to="J22" priority="1" numLanes="1" speed="11.11"/>
    <edge id="J22_J12" from="J22" to="J12" priority="1" numLanes="1" speed="11.11"/>
    <edge id="in_E2" from="E2" to="J22" priority="1" numLanes="1" speed="11.11"/>
    <edge id="out_E2" from="J22" to="E2" priority="1" numLanes="1" speed="11.11"/>
    <!-- north-south streets (column 1 is the 2+2-lane main street) -->
    <edge id="in_S0" from="S0" to="J00" priority="1" numLanes="1" speed="11.11"/>
    <edge id="out_S0" from="J00" to="S0" priority="1" numLanes="1" speed="11.11"/>
    <edge id="J00_J01" from="J00" to="J01" priority="1" numLanes="1" speed="11.11"/>
    <edge id="J01_J00" from="J01" to="J00" priority="1" numLanes="1" speed="11.11"/>
    <edge id="J01_J02" from="J01" to="J02" priority="1" numLanes="1" speed="11.11"/>
    <edge id="J02_J01" from="J02" to="J01" priority="1" numLanes="1" speed="11.11"/>
    <edge id="in_N0" from="N0" to="J02" priority="1" numLanes="1" speed="11.11"/>
    <edge id="out_N0" from="J02" to="N0" priority="1" numLanes="1" speed="11.11"/>
    <edge id="in_S1" from="S1" to="J10" priority="2" numLanes="2" speed="11.11"/>
    <edge id="out_S1" from="J10" to="S1" priority="2" numLanes="2" speed="11.11"/>
    <edge id="J10_J11" from="J10" to="J11" priority="2" numLanes="2" speed="11.11"/>
    <edge id="J11_J10" from="J11" to="J10" priority="2" numLanes="2" speed="11.11"/>
    <edge id="J11_J12" from="J11" to="J12" priority="2" numLanes="2" speed="11.11"/>
    <edge id="J12_J11" from="J12" to="J11" priority="2" numLanes="2" speed="11.11"/>
    <edge id="in_N1" from="N1" to="J12" priority="2" numLanes="2" speed="11.11"/>
    <edge id="out_N1" from="J12" to="N1" priority="2" numLanes="2" speed="11.11"/>
    <edge id="in_S2" from="S2" to="J20" priority="1" numLanes="1" speed="11.11"/>
    <edge id="out_S2" from="J20" to="S2" priority="1" numLanes="1" speed="11.11"/>
    <edge id="J20_J21" from="J20" to="J21" priority="1" numLanes="1" speed="11.11"/>
    <edge id="J21_J20" from="J21" to="J20" priority="1" numLanes="1" speed="11.11"/>
    <edge id="J21_J22" from="J21" to="J22" priority="1" numLanes="1" speed="11.11"/>
    <edge id="J22_J21" from="J22" to="J21" priority="1" numLanes="1" speed="11.11"/>
    <edge id="in_N2" from="N2" to="J22" priority="1" numLanes="1" speed="11.11"/>
    <edge id="out_N2" from="J22" to="N2" priority="1" numLanes="1" speed="11.11"/>
</edges>
