<?xml version="1.0"?>
<!-- Joinery: RAMP easy 1, the "w": three beams stand on the base b7 (at its joints 1, 3 and 5); 4 beams, 3 pegs. Beams from ramp_beams.xml. -->
<assembly>
  <component beam="b7" base="True"/>
  <component beam="b4"/>
  <component beam="b5"/>
  <component beam="b1"/>
  <connection name="C1"><element component="b4" joint="b4j1"/><element component="b7" joint="b7j1"/></connection>
  <connection name="C2"><element component="b5" joint="b5j1"/><element component="b7" joint="b7j5"/></connection>
  <connection name="C3"><element component="b1" joint="b1j1"/><element component="b7" joint="b7j3"/></connection>
</assembly>
