"""From simulation to hardware: the board program's export and hardware in the loop."""
