<?xml version="1.0"?>
<!-- Joinery: thesis domain D3 (= RAMP medium 3): the rectangle with two uprights; 6 beams, 8 pegs. Beams from ramp_beams.xml. -->
<assembly>
  <component beam="b7" base="True"/>
  <component beam="b4"/>
  <component beam="b5"/>
  <component beam="b1"/>
  <component beam="b2"/>
  <component beam="b8" flipped="True"/>
  <connection name="C1"><element component="b4" joint="b4j1"/><element component="b7" joint="b7j1"/></connection>
  <connection name="C2"><element component="b5" joint="b5j1"/><element component="b7" joint="b7j5"/></connection>
  <connection name="C3"><element component="b4" joint="b4j3"/><element component="b8" joint="b8j1"/></connection>
  <connection name="C4"><element component="b5" joint="b5j3"/><element component="b8" joint="b8j5"/></connection>
  <connection name="C5"><element component="b1" joint="b1j1"/><element component="b7" joint="b7j2"/></connection>
  <connection name="C6"><element component="b1" joint="b1j3"/><element component="b8" joint="b8j2"/></connection>
  <connection name="C7"><element component="b2" joint="b2j1"/><element component="b7" joint="b7j4"/></connection>
  <connection name="C8"><element component="b2" joint="b2j3"/><element component="b8" joint="b8j4"/></connection>
</assembly>
