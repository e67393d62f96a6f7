# Screwing attaches ?target to ?other like inserting (placed only if ?other is), and the skill
# lets go of the screw once it is tight (Sec. 7.2.2: no separate release); whether it secures
# parts is derived by the rules.
PREFIX fa: <https://flexasm.org/ontology/assembly_base#>
DELETE { GRAPH ?world { ?arm fa:holds ?target } }
INSERT { GRAPH ?world { ?target fa:attachedTo ?other } }
WHERE {
  VALUES (?world ?asm ?arm ?target ?other) { $BINDINGS }
} ;
INSERT { GRAPH ?world { ?target fa:isPlaced true } }
WHERE {
  VALUES (?world ?asm ?arm ?target ?other) { $BINDINGS }
  GRAPH ?world { ?other fa:isPlaced true }
}
