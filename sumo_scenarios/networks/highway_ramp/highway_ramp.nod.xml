<?xml version="1.0" encoding="UTF-8"?>
<!-- Highway with an on-ramp (HR): 1.3 km of 2-lane motorway (120 km/h) eastbound; a 1-lane on-ramp (80 km/h) joins
     at x=600 m onto a 250 m acceleration lane (lane 0 of `merge`) that ends at x=850 m. -->
<nodes>
    <node id="h0" x="0.00" y="0.00" type="priority"/>
    <node id="h1" x="600.00" y="0.00" type="priority"/>
    <node id="h2" x="850.00" y="0.00" type="priority"/>
    <node id="h3" x="1300.00" y="0.00" type="priority"/>
    <node id="r0" x="250.00" y="-90.00" type="priority"/>
</nodes>
