<?xml version="1.0" encoding="UTF-8"?>
<!-- Unsignalised intersection (UI): a priority junction; the major road runs east-west (2 lanes per direction),
     the minor road north-south (1 lane per direction) yields. Arms are 200 m long. -->
<nodes>
    <node id="C" x="0.00" y="0.00" type="priority"/>
    <node id="nE" x="200.00" y="0.00" type="priority"/>
    <node id="nW" x="-200.00" y="0.00" type="priority"/>
    <node id="nN" x="0.00" y="200.00" type="priority"/>
    <node id="nS" x="0.00" y="-200.00" type="priority"/>
</nodes>
