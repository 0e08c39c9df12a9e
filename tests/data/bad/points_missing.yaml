units: mm
