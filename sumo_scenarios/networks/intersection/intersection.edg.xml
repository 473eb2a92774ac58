<?xml version="1.0" encoding="UTF-8"?>
<!-- Intersection (UI) edges: in_X from arm X to the centre, out_X back out. -->
<edges>
    <edge id="in_E" from="nE" to="C" priority="3" numLanes="2" speed="13.89"/>
    <edge id="out_E" from="C" to="nE" priority="3" numLanes="2" speed="13.89"/>
    <edge id="in_W" from="nW" to="C" priority="3" numLanes="2" speed="13.89"/>
    <edge id="out_W" from="C" to="nW" priority="3" numLanes="2" speed="13.89"/>
    <edge id="in_N" from="nN" to="C" priority="1" numLanes="1" speed="11.11"/>
    <edge id="out_N" from="C" to="nN" priority="1" numLanes="1" speed="11.11"/>
    <edge id="in_S" from="nS" to="C" priority="1" numLanes="1" speed="11.11"/>
    <edge id="out_S" from="C" to="nS" priority="1" numLanes="1" speed="11.11"/>
</edges>
