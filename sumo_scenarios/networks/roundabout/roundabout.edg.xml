<?xml version="1.0" encoding="UTF-8"?>
<!-- Roundabout (RA) edges: arms in_X/out_X (50 km/h), ring edges ring_XY counter-clockwise (30 km/h).
     The <roundabout> element gives the ring right of way, so entering vehicles yield. -->
<edges>
    <edge id="in_E" from="oE" to="rE" priority="1" numLanes="1" speed="13.89"/>
    <edge id="out_E" from="rE" to="oE" priority="1" numLanes="1" speed="13.89"/>
    <edge id="in_N" from="oN" to="rN" priority="1" numLanes="1" speed="13.89"/>
    <edge id="out_N" from="rN" to="oN" priority="1" numLanes="1" speed="13.89"/>
    <edge id="in_W" from="oW" to="rW" priority="1" numLanes="1" speed="13.89"/>
    <edge id="out_W" from="rW" to="oW" priority="1" numLanes="1" speed="13.89"/>
    <edge id="in_S" from="oS" to="rS" priority="1" numLanes="1" speed="13.89"/>
    <edge id="out_S" from="rS" to="oS" priority="1" numLanes="1" speed="13.89"/>
    <edge id="ring_EN" from="rE" to="rN" priority="2" numLanes="1" speed="8.33" shape="30.00,0.00 29.54,5.21 28.19,10.26 25.98,15.00 22.98,19.28 19.28,22.98 15.00,25.98 10.26,28.19 5.21,29.54 0.00,30.00"/>
    <edge id="ring_NW" from="rN" to="rW" priority="2" numLanes="1" speed="8.33" shape="0.00,30.00 -5.21,29.54 -10.26,28.19 -15.00,25.98 -19.28,22.98 -22.98,19.28 -25.98,15.00 -28.19,10.26 -29.54,5.21 -30.00,0.00"/>
    <edge id="ring_WS" from="rW" to="rS" priority="2" numLanes="1" speed="8.33" shape="-30.00,0.00 -29.54,-5.21 -28.19,-10.26 -25.98,-15.00 -22.98,-19.28 -19.28,-22.98 -15.00,-25.98 -10.26,-28.19 -5.21,-29.54 -0.00,-30.00"/>
    <edge id="ring_SE" from="rS" to="rE" priority="2" numLanes="1" speed="8.33" shape="-0.00,-30.00 5.21,-29.54 10.26,-28.19 15.00,-25.98 19.28,-22.98 22.98,-19.28 25.98,-15.00 28.19,-10.26 29.54,-5.21 30.00,-0.00"/>
    <roundabout nodes="rE rN rW rS" edges="ring_EN ring_NW ring_WS ring_SE"/>
</edges>
