# Screwing places ?target in ?other like inserting; whether it secures is derived by the rules.
PREFIX fa: <https://flexasm.org/ontology/assembly_base#>
INSERT { GRAPH ?world { ?target fa:isPlaced true ; fa:attachedTo ?other } }
WHERE { VALUES (?world ?asm ?arm ?target ?other) { $BINDINGS } }
