<?xml version="1.0" encoding="UTF-8"?>
<!-- Roundabout (RA): 4 arms, single-lane ring (radius 30 m), 180 m approach arms. -->
<nodes>
    <node id="rE" x="30.00" y="0.00" type="priority"/>
    <node id="oE" x="210.00" y="0.00" type="priority"/>
    <node id="rN" x="0.00" y="30.00" type="priority"/>
    <node id="oN" x="0.00" y="210.00" type="priority"/>
    <node id="rW" x="-30.00" y="0.00" type="priority"/>
    <node id="oW" x="-210.00" y="0.00" type="priority"/>
    <node id="rS" x="-0.00" y="-30.00" type="priority"/>
    <node id="oS" x="-0.00" y="-210.00" type="priority"/>
</nodes>
