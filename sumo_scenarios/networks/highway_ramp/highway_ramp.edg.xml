<?xml version="1.0" encoding="UTF-8"?>
<!-- Highway (HR) edges. `merge` has 3 lanes: lane 0 is the acceleration lane fed by the ramp. -->
<edges>
    <edge id="up" from="h0" to="h1" priority="3" numLanes="2" speed="33.33"/>
    <edge id="merge" from="h1" to="h2" priority="3" numLanes="3" speed="33.33">
        <lane index="0" acceleration="true"/>
    </edge>
    <edge id="down" from="h2" to="h3" priority="3" numLanes="2" speed="33.33"/>
    <edge id="ramp" from="r0" to="h1" priority="1" numLanes="1" speed="22.22" shape="250.00,-90.00 400.00,-45.00 500.00,-20.00 560.00,-9.00 600.00,-4.80"/>
</edges>
