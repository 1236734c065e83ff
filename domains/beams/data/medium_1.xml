<?xml version="1.0"?>
<!-- Joinery: RAMP medium 1: the uprights b4 and b1 on the base b7, closed by b9 from the middle of b4 to b1; 4 beams, 4 pegs. Beams from ramp_beams.xml. -->
<assembly>
  <component beam="b7" base="True"/>
  <component beam="b4"/>
  <component beam="b1"/>
  <component beam="b9"/>
  <connection name="C1"><element component="b4" joint="b4j1"/><element component="b7" joint="b7j1"/></connection>
  <connection name="C2"><element component="b4" joint="b4j2"/><element component="b9" joint="b9j1"/></connection>
  <connection name="C3"><element component="b1" joint="b1j1"/><element component="b7" joint="b7j3"/></connection>
  <connection name="C4"><element component="b9" joint="b9j3"/><element component="b1" joint="b1j2"/></connection>
</assembly>
